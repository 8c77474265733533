# The torqued C and C++ clients as a CMake package:
#
#   cmake -S client/c -B build && cmake --build build && cmake --install build --prefix PREFIX
#
# builds libtorqued_client_c (by cargo, release) and the examples, and installs the libraries,
# torqued.h, torqued.hpp, PREFIX/lib/cmake/torqued/torquedConfig.cmake (find_package(torqued
# CONFIG) gives the target torqued::client) and PREFIX/lib/pkgconfig/torqued.pc.
# -DTORQUED_PREBUILT_LIB_DIR=DIR takes libtorqued_client_c.so and .a from DIR instead of
# running cargo (e.g. target/release after `cargo build -p torqued-client-c --release`).
cmake_minimum_required(VERSION 3.16)
project(torqued VERSION 0.1.0 LANGUAGES C CXX)

option(TORQUED_BUILD_EXAMPLES "Build the C and C++ examples" ON)
set(TORQUED_PREBUILT_LIB_DIR "" CACHE PATH "Directory holding a built libtorqued_client_c")

include(GNUInstallDirs)
set(torqued_c_include ${CMAKE_CURRENT_SOURCE_DIR}/include)
set(torqued_cpp_include ${CMAKE_CURRENT_SOURCE_DIR}/../cpp/include)

if(TORQUED_PREBUILT_LIB_DIR)
  set(torqued_lib_dir ${TORQUED_PREBUILT_LIB_DIR})
  add_custom_target(torqued_client_c_build)
else()
  find_program(CARGO cargo REQUIRED)
  set(cargo_target ${CMAKE_CURRENT_BINARY_DIR}/cargo)
  set(torqued_lib_dir ${cargo_target}/release)
  add_custom_command(
    OUTPUT ${torqued_lib_dir}/libtorqued_client_c.so ${torqued_lib_dir}/libtorqued_client_c.a
    COMMAND ${CARGO} build -p torqued-client-c --release --target-dir ${cargo_target}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "cargo build -p torqued-client-c --release"
    VERBATIM)
  add_custom_target(torqued_client_c_build ALL
    DEPENDS ${torqued_lib_dir}/libtorqued_client_c.so ${torqued_lib_dir}/libtorqued_client_c.a)
endif()

# In this build tree: torqued::client, as an installed tree gives it.
add_library(torqued_client INTERFACE)
add_library(torqued::client ALIAS torqued_client)
add_dependencies(torqued_client torqued_client_c_build)
target_include_directories(torqued_client INTERFACE
  $<BUILD_INTERFACE:${torqued_c_include}> $<BUILD_INTERFACE:${torqued_cpp_include}>)
target_link_libraries(torqued_client INTERFACE $<BUILD_INTERFACE:${torqued_lib_dir}/libtorqued_client_c.so>)
target_link_options(torqued_client INTERFACE $<BUILD_INTERFACE:-Wl,-rpath,${torqued_lib_dir}>)

if(TORQUED_BUILD_EXAMPLES)
  add_executable(control_loop examples/control_loop.c)
  target_link_libraries(control_loop PRIVATE torqued::client m)
  add_executable(latency examples/latency.c)
  target_link_libraries(latency PRIVATE torqued::client m)
  find_package(Eigen3 CONFIG)
  if(Eigen3_FOUND)
    add_executable(eigen_controller ../cpp/examples/eigen_controller.cpp)
    target_compile_features(eigen_controller PRIVATE cxx_std_17)
    target_link_libraries(eigen_controller PRIVATE torqued::client Eigen3::Eigen)
  else()
    message(STATUS "Eigen3 not found: eigen_controller is not built")
  endif()
endif()

install(FILES ${torqued_lib_dir}/libtorqued_client_c.so ${torqued_lib_dir}/libtorqued_client_c.a
  DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${torqued_c_include}/torqued.h ${torqued_cpp_include}/torqued.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
configure_file(cmake/torquedConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/torquedConfig.cmake @ONLY)
configure_file(cmake/torqued.pc.in ${CMAKE_CURRENT_BINARY_DIR}/torqued.pc @ONLY)
include(CMakePackageConfigHelpers)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/torquedConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/torquedConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/torquedConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/torqued)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/torqued.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
