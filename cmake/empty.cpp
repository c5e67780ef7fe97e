// libbbn.so is the static library's objects linked whole (cmake/package.cmake); CMake wants at
// least one source of its own for a shared library target.
