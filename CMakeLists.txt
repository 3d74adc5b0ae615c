# impactpb's one compiled module, impactpb.sim._kernel (nanobind), built by scikit-build-core.
#
# Pinocchio, Boost and Eigen come from the pip wheels `pin` (with `libpinocchio`) and
# `cmeel-eigen`, which install them under site-packages/cmeel.prefix. The module links
# against that libpinocchio_default.so, so the `pin` of the build must be the `pin` of the
# run: pyproject.toml pins it exactly in both places.
cmake_minimum_required(VERSION 3.18...3.31)
project(impactpb_kernel LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)

execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
find_package(nanobind CONFIG REQUIRED)

# The cmeel.prefix folder of an installed distribution (pin, cmeel-eigen).
function(cmeel_prefix dist out)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
      "import importlib.metadata as m; print(m.distribution('${dist}').locate_file('cmeel.prefix'))"
    OUTPUT_VARIABLE prefix OUTPUT_STRIP_TRAILING_WHITESPACE
    RESULT_VARIABLE status ERROR_VARIABLE error)
  if(NOT status EQUAL 0 OR NOT IS_DIRECTORY "${prefix}")
    message(FATAL_ERROR "cannot locate the cmeel.prefix of the '${dist}' wheel: ${error}")
  endif()
  set(${out} "${prefix}" PARENT_SCOPE)
endfunction()

cmeel_prefix(pin PIN_PREFIX)
cmeel_prefix(cmeel-eigen EIGEN_PREFIX)
message(STATUS "pin prefix: ${PIN_PREFIX}; Eigen prefix: ${EIGEN_PREFIX}")

# not cached across configures: pip's isolated build environment moves every time
foreach(var PINOCCHIO_INCLUDE_DIR EIGEN_INCLUDE_DIR PINOCCHIO_LIBRARY BOOST_SERIALIZATION_LIBRARY)
  unset(${var} CACHE)
endforeach()
find_path(PINOCCHIO_INCLUDE_DIR pinocchio/multibody.hpp
  PATHS "${PIN_PREFIX}/include" NO_DEFAULT_PATH REQUIRED)
find_path(EIGEN_INCLUDE_DIR Eigen/Core
  PATHS "${EIGEN_PREFIX}/include/eigen3" NO_DEFAULT_PATH REQUIRED)
find_library(PINOCCHIO_LIBRARY pinocchio_default
  PATHS "${PIN_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)
find_library(BOOST_SERIALIZATION_LIBRARY boost_serialization
  PATHS "${PIN_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

nanobind_add_module(_kernel NB_STATIC impactpb/sim/_kernel.cpp)
target_include_directories(_kernel SYSTEM PRIVATE "${PINOCCHIO_INCLUDE_DIR}" "${EIGEN_INCLUDE_DIR}")
# the compile definitions Pinocchio's CMake targets export (pinocchioTargets.cmake)
target_compile_definitions(_kernel PRIVATE
  PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
  BOOST_MPL_LIMIT_LIST_SIZE=30
  BOOST_MPL_LIMIT_VECTOR_SIZE=30
  BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  BOOST_FUSION_INVOKE_MAX_ARITY=12)
target_compile_options(_kernel PRIVATE $<$<CONFIG:Release>:-O3>)  # portable: no -march=native
target_link_libraries(_kernel PRIVATE
  "${PINOCCHIO_LIBRARY}" "${BOOST_SERIALIZATION_LIBRARY}" OpenMP::OpenMP_CXX)

# Installed: site-packages/impactpb/sim/_kernel*.so next to site-packages/cmeel.prefix/lib.
# Linked with that RPATH from the start: the build never points into pip's temporary build
# environment, so an install never has to rewrite it.
set_target_properties(_kernel PROPERTIES
  INSTALL_RPATH "$ORIGIN/../../cmeel.prefix/lib"
  BUILD_WITH_INSTALL_RPATH TRUE)

install(TARGETS _kernel LIBRARY DESTINATION impactpb/sim)
