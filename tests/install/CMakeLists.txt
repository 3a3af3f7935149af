# The installed package: `cmake --install` of this build into a scratch prefix, then a small
# downstream project (downstream/) configured with only that prefix, built and run
# (install_downstream.cmake says what is checked).
add_test(NAME install_downstream_test
  COMMAND ${CMAKE_COMMAND}
          -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DDOWNSTREAM_DIR=${CMAKE_CURRENT_SOURCE_DIR}/downstream
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
          -DGENERATOR=${CMAKE_GENERATOR}
          -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
          -DC_COMPILER=${CMAKE_C_COMPILER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install_downstream.cmake)
set_tests_properties(install_downstream_test PROPERTIES LABELS "install" TIMEOUT 300)
