# A downstream project of the installed AtomGym package (tests/install): it sees the package
# only through CMAKE_PREFIX_PATH.
cmake_minimum_required(VERSION 3.25)
project(atom_gym_downstream LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(AtomGym 0.1 CONFIG REQUIRED COMPONENTS server)

# The algorithm library, the simulator and the client's conversions together.
add_executable(downstream main.cc)
target_link_libraries(downstream PRIVATE AtomGym::algorithms AtomGym::env AtomGym::client)

# The server as a library, in-process, and the client talking to it.
add_executable(embedded_server embedded_server.cc)
target_link_libraries(embedded_server PRIVATE AtomGym::server AtomGym::client)

# The client alone: it must link without Box2D and without the algorithms. First the link
# closures as the package declares them (static libraries: linking a library the client does not
# call would still bring its dependencies onto every client's link line): the client's holds no
# simulator or algorithms, the conversion library's not even gRPC.
function(link_closure target out)
  set(closure "")
  set(todo ${target})
  list(LENGTH todo left)
  while(left GREATER 0)
    list(POP_FRONT todo target)
    list(LENGTH todo left)
    if(target IN_LIST closure OR NOT TARGET ${target})
      continue()
    endif()
    list(APPEND closure ${target})
    get_target_property(deps ${target} INTERFACE_LINK_LIBRARIES)
    if(NOT deps)
      continue()
    endif()
    foreach(dep IN LISTS deps)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" dep "${dep}")
      list(APPEND todo ${dep})
    endforeach()
    list(LENGTH todo left)
  endwhile()
  set(${out} ${closure} PARENT_SCOPE)
endfunction()
link_closure(AtomGym::client closure)
foreach(heavy AtomGym::algorithms AtomGym::env box2d::box2d)
  if(heavy IN_LIST closure)
    message(FATAL_ERROR "AtomGym::client links ${heavy} (closure: ${closure})")
  endif()
endforeach()
link_closure(AtomGym::proto_convert convert_closure)
foreach(heavy AtomGym::algorithms AtomGym::env box2d::box2d AtomGym::services_proto gRPC::grpc++)
  if(heavy IN_LIST convert_closure)
    message(FATAL_ERROR "AtomGym::proto_convert links ${heavy} (closure: ${convert_closure})")
  endif()
endforeach()
list(FILTER closure INCLUDE REGEX "^AtomGym::")
message(STATUS "AtomGym::client links: ${closure}")
add_executable(client_only client_only.cc)
target_link_libraries(client_only PRIVATE AtomGym::client)

# The conversion library alone: no gRPC.
add_executable(convert_only convert_only.cc)
target_link_libraries(convert_only PRIVATE AtomGym::proto_convert)
