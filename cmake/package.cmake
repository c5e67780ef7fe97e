# The installable C++ package (issue 17): `make install` puts libbbn.so, the public headers, the
# bbn CLI, the CMake package (find_package(bbn CONFIG) -> bbn::bbn) and the Python module under
# CMAKE_INSTALL_PREFIX.
#
# The installed library is shared: it is the static library's objects (position-independent, see
# CMakeLists.txt) linked whole into libbbn.so together with everything they need (TBB, fmt,
# FFTW, OpenCV, Embree, GMP/MPFR), so none of those are part of bbn::bbn's interface. The public
# headers (include/bbn) include only the standard library and Eigen, which is therefore the one
# dependency the package config finds for its users. CLI11 is used by the CLI only.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

add_library(bbn_shared SHARED ${CMAKE_SOURCE_DIR}/cmake/empty.cpp)
set_target_properties(bbn_shared PROPERTIES OUTPUT_NAME bbn EXPORT_NAME bbn
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
target_link_libraries(bbn_shared PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,bbn>"
                                 PUBLIC Eigen3::Eigen)
# Every symbol of an archive member is kept, but a symbol the objects only reference must resolve
# now, not in the program that loads libbbn.so.
target_link_options(bbn_shared PRIVATE -Wl,--no-undefined)
target_include_directories(bbn_shared PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(bbn_shared PUBLIC cxx_std_20)
add_library(bbn::bbn ALIAS bbn_shared)

install(TARGETS bbn_shared EXPORT bbnTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/include/bbn DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS bbn_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT bbnTargets NAMESPACE bbn:: FILE bbnTargets.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bbn)
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/bbnConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/cmake/bbnConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bbn)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cmake/bbnConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cmake/bbnConfig.cmake ${CMAKE_BINARY_DIR}/cmake/bbnConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bbn)
