# clients: C++ client library, atom-bench, atom-bridge, python package.
add_subdirectory(cpp)
add_subdirectory(bench)
add_subdirectory(dataset)
add_subdirectory(python)
add_subdirectory(bridge)
