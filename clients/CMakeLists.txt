# clients: C++ client library, atom-bench, atom-bridge, python package.
add_subdirectory(bench)
add_subdirectory(dataset)
