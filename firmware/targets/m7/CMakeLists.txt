# The control core for a Cortex-M7 (make cross-m7): the laws, the robot model, the protocol's frame
# guard and codec, the supervisor and the door and guided steps; not io/ (sockets), not the TOML or GMR
# file loaders (an MCU has no file system: parameters and the model come in as structs, see
# tests/m7/golden_gen.cpp). One static library per module, so arm-none-eabi-size tells each one's cost.
#   cmake -S firmware/targets/m7 -B build/m7 -DCMAKE_TOOLCHAIN_FILE=firmware/targets/m7/cortex-m7.cmake \
#         -DVARIMP_GEN=build/gen -DVARIMP_GOLDEN=build/m7/gen
cmake_minimum_required(VERSION 3.20)
project(varimp_m7 C CXX)
set(CMAKE_C_STANDARD 11)
set(CMAKE_CXX_STANDARD 17)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(TOP ${CMAKE_CURRENT_SOURCE_DIR}/../../..)
set(VARIMP_GEN "" CACHE PATH "the host build's generated sources (build/gen: the DBC codec)")
set(VARIMP_GOLDEN "" CACHE PATH "golden_gen's output (golden_data.c/.h)")
find_path(EIGEN3_INCLUDE Eigen/Dense PATHS /usr/include/eigen3 NO_CMAKE_FIND_ROOT_PATH REQUIRED)

# -ffp-contract=off: no fused multiply-add where the source has a multiply and an add, as on the x86-64
# host (which has no FMA in its baseline ISA), so both round alike; EIGEN_NO_MALLOC and NDEBUG keep
# Eigen's dynamic paths and asserts out.
set(CORE_FLAGS -O2 -ffunction-sections -fdata-sections -ffp-contract=off -Wall -Wextra -Werror -Wno-psabi)
set(CORE_DEFS NDEBUG EIGEN_NO_MALLOC EIGEN_NO_DEBUG EIGEN_DONT_VECTORIZE)
function(core_module name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${TOP}/firmware ${VARIMP_GEN}/protocol ${VARIMP_GEN})
  target_include_directories(${name} SYSTEM PUBLIC ${EIGEN3_INCLUDE})
  target_compile_options(${name} PRIVATE ${CORE_FLAGS})
  target_compile_definitions(${name} PUBLIC ${CORE_DEFS})
endfunction()
set(VARIMP_FIRMWARE ${TOP}/firmware)
include(${TOP}/firmware/sources.cmake)  # the host's module lists, their *_CORE parts
core_module(m7_common ${VARIMP_COMMON_CORE})
core_module(m7_robot ${VARIMP_ROBOT_CORE})
core_module(m7_laws ${VARIMP_LAWS_CORE})
core_module(m7_protocol ${VARIMP_PROTOCOL_CORE})
core_module(m7_supervisor ${VARIMP_SUPERVISOR_CORE})
core_module(m7_control ${VARIMP_CONTROL_CORE})
set(CORE m7_control m7_supervisor m7_protocol m7_laws m7_robot m7_common)

# No heap: any reference to malloc and friends or to operator new/delete is renamed to a __wrap_ symbol
# that nothing defines, so the link fails naming it ("undefined reference to `__wrap_malloc'").
set(NO_HEAP malloc calloc realloc free _malloc_r _calloc_r _realloc_r _free_r memalign posix_memalign
    _Znwj _Znaj _ZdlPv _ZdaPv _ZdlPvj _ZdaPvj _ZnwjRKSt9nothrow_t _ZnajRKSt9nothrow_t)
list(TRANSFORM NO_HEAP PREPEND "-Wl,--wrap=")
set(TARGET_LINK -nostartfiles -T${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld -Wl,--gc-sections ${NO_HEAP})

add_library(m7_board STATIC startup.c semihost.c)
target_include_directories(m7_board PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(m7_board PRIVATE ${CORE_FLAGS})

# the golden-vector replay (tests/m7): run by tests/m7/run_m7.py on qemu-system-arm -M mps2-an500
add_executable(m7_replay.elf ${TOP}/tests/m7/replay.c ${TOP}/tests/m7/golden_sets.c ${VARIMP_GOLDEN}/golden_data.c)
target_include_directories(m7_replay.elf PRIVATE ${TOP}/tests/m7 ${VARIMP_GOLDEN})
target_compile_options(m7_replay.elf PRIVATE ${CORE_FLAGS})
target_link_libraries(m7_replay.elf PRIVATE ${CORE} m7_board m)
target_link_options(m7_replay.elf PRIVATE ${TARGET_LINK} -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/m7_replay.map)
# linked by the C driver: the core needs nothing of libstdc++'s runtime (only its headers:
# libstdc++-arm-none-eabi-dev), and the map shows no member of it was ever pulled in
set_target_properties(m7_replay.elf PROPERTIES LINKER_LANGUAGE C)

# the no-heap rule shown failing: the same core plus one object that allocates (built only on request)
add_executable(m7_heap_probe.elf EXCLUDE_FROM_ALL ${TOP}/tests/m7/heap_probe.cpp)
target_compile_options(m7_heap_probe.elf PRIVATE ${CORE_FLAGS})
target_link_libraries(m7_heap_probe.elf PRIVATE ${CORE} m7_board m)
target_link_options(m7_heap_probe.elf PRIVATE ${TARGET_LINK})
set_target_properties(m7_heap_probe.elf PROPERTIES LINKER_LANGUAGE C)
