# varimp_ctrl for arm64 Linux (make cross-aarch64): the same sources as the host's controller, linked
# statically (runs on any arm64 Linux, and here under qemu-aarch64) with LCM 1.5.3 from its PyPI arm64
# wheel and glib from Debian's arm64 multiarch packages; toml++ header-only.
#   cmake -S firmware/targets/aarch64 -B build/aarch64 -DCMAKE_TOOLCHAIN_FILE=firmware/targets/aarch64/aarch64-linux-gnu.cmake \
#         -DVARIMP_GEN=build/gen -DVARIMP_LCM_ARM64=DIR   (DIR: the unpacked wheel's lib/ and include/)
cmake_minimum_required(VERSION 3.20)
set(TOP ${CMAKE_CURRENT_SOURCE_DIR}/../../..)
file(STRINGS "${TOP}/tools/VERSION" VARIMP_VERSION LIMIT_COUNT 1)
project(varimp_aarch64 VERSION ${VARIMP_VERSION} LANGUAGES C CXX)
set(CMAKE_C_STANDARD 11)
set(CMAKE_CXX_STANDARD 17)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(VARIMP_GEN "" CACHE PATH "the host build's generated sources (build/gen)")
set(VARIMP_LCM_ARM64 "" CACHE PATH "LCM for arm64: a folder with lib/liblcm.a and include/lcm/")
find_path(EIGEN3_INCLUDE Eigen/Dense PATHS /usr/include/eigen3 NO_CMAKE_FIND_ROOT_PATH REQUIRED)
find_path(TOMLPP_INCLUDE toml++/toml.h PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH REQUIRED)
find_library(GLIB_STATIC libglib-2.0.a PATHS /usr/lib/aarch64-linux-gnu NO_CMAKE_FIND_ROOT_PATH REQUIRED)
find_library(PCRE2_STATIC libpcre2-8.a PATHS /usr/lib/aarch64-linux-gnu NO_CMAKE_FIND_ROOT_PATH REQUIRED)
set(GLIB_INCLUDES /usr/include/glib-2.0 /usr/lib/aarch64-linux-gnu/glib-2.0/include)

add_compile_definitions(VARIMP_VERSION="${PROJECT_VERSION}" TOML_HEADER_ONLY=1)
set(F ${TOP}/firmware)
file(GLOB LCM_C ${VARIMP_GEN}/lcm/c/*.c)
set(VARIMP_FIRMWARE ${F})
include(${F}/sources.cmake)  # the host's module lists: every source the host's varimp_ctrl has
add_executable(varimp_ctrl ${VARIMP_CTRL_ALL} ${LCM_C})
target_include_directories(varimp_ctrl PRIVATE ${F} ${VARIMP_GEN}/protocol ${VARIMP_GEN} ${VARIMP_GEN}/lcm/c ${VARIMP_GEN}/lcm/cpp)
target_include_directories(varimp_ctrl SYSTEM PRIVATE ${EIGEN3_INCLUDE} ${TOMLPP_INCLUDE} ${VARIMP_LCM_ARM64}/include ${GLIB_INCLUDES})
target_compile_options(varimp_ctrl PRIVATE -O2 -ffp-contract=off -Wall -Wextra -Werror -Wno-psabi)
target_link_libraries(varimp_ctrl PRIVATE ${VARIMP_LCM_ARM64}/lib/liblcm.a ${GLIB_STATIC} ${PCRE2_STATIC} m pthread)
target_link_options(varimp_ctrl PRIVATE -static)
