cmake_minimum_required(VERSION 3.25)
# the one version of varimp: tools/VERSION (the Python package reads it too); every program prints it (--version)
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/tools/VERSION" VARIMP_VERSION LIMIT_COUNT 1)
project(varimp VERSION ${VARIMP_VERSION} LANGUAGES C CXX)
add_compile_definitions(VARIMP_VERSION="${PROJECT_VERSION}")
include(GNUInstallDirs)

# The Makefile passes the project venv's python (tools/install-deps.sh makes it).
set(VARIMP_PYTHON "${CMAKE_SOURCE_DIR}/.venv/bin/python" CACHE FILEPATH "python of the project venv")
option(VARIMP_SANITIZE "build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VARIMP_FUZZ "also build the libFuzzer targets (needs clang: make fuzz)" OFF)

# compile_commands.json: tests/py/test_dbc_rename.py recompiles the bus glue against a changed DBC with it
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

set(VARIMP_STRICT -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wdouble-promotion -Werror)
# lcm-gen's C and LCM's own headers are clean for these, not for -Wconversion
set(VARIMP_GENERATED_WARNINGS -Wall -Wextra -Wpedantic -Werror)
if(VARIMP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(VARIMP_FUZZ)
  # every object carries libFuzzer's coverage hooks (the parsers live in the libraries), under ASan + UBSan
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(GLIB REQUIRED IMPORTED_TARGET glib-2.0)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(console_bridge REQUIRED)  # urdfdom reports malformed elements through it
find_package(tomlplusplus 3.3 REQUIRED)

# ---- LCM (PyPI lcm 1.5.3 in the venv: lcm-gen, headers, static library) ----
execute_process(COMMAND "${VARIMP_PYTHON}" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])"
                OUTPUT_VARIABLE VARIMP_SITE OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
set(LCM_GEN "${VARIMP_SITE}/bin/lcm-gen")
if(NOT EXISTS "${LCM_GEN}")
  message(FATAL_ERROR "lcm-gen not found at ${LCM_GEN}: run tools/install-deps.sh (make does)")
endif()
add_library(lcm_static STATIC IMPORTED)
set_target_properties(lcm_static PROPERTIES IMPORTED_LOCATION "${VARIMP_SITE}/lib/liblcm.a")
target_include_directories(lcm_static SYSTEM INTERFACE "${VARIMP_SITE}/include")
target_link_libraries(lcm_static INTERFACE PkgConfig::GLIB)

set(GEN "${CMAKE_BINARY_DIR}/gen")
file(GLOB LCM_TYPES CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/lcm_types/*.lcm")
set(LCM_C_SOURCES "")
set(LCM_OUTPUTS "")
foreach(t ${LCM_TYPES})
  get_filename_component(stem ${t} NAME_WE)        # varimp_telemetry_t
  string(REGEX REPLACE "^varimp_" "" short ${stem})  # telemetry_t
  list(APPEND LCM_C_SOURCES "${GEN}/lcm/c/${stem}.c")
  list(APPEND LCM_OUTPUTS "${GEN}/lcm/c/${stem}.c" "${GEN}/lcm/c/${stem}.h"
       "${GEN}/lcm/cpp/varimp/${short}.hpp" "${GEN}/lcm/python/varimp/${short}.py")
endforeach()
add_custom_command(
  OUTPUT ${LCM_OUTPUTS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN}/lcm/c ${GEN}/lcm/cpp ${GEN}/lcm/python
  COMMAND "${LCM_GEN}" --lazy -c --c-cpath ${GEN}/lcm/c --c-hpath ${GEN}/lcm/c
          -x --cpp-hpath ${GEN}/lcm/cpp -p --ppath ${GEN}/lcm/python ${LCM_TYPES}
  DEPENDS ${LCM_TYPES}
  COMMENT "lcm-gen: C, C++ and Python types from lcm_types/")
add_library(varimp_lcmtypes STATIC ${LCM_C_SOURCES})
target_include_directories(varimp_lcmtypes SYSTEM PUBLIC ${GEN}/lcm/c ${GEN}/lcm/cpp)
target_link_libraries(varimp_lcmtypes PUBLIC lcm_static)
target_compile_options(varimp_lcmtypes PRIVATE ${VARIMP_GENERATED_WARNINGS})

# Java types in a jar for LCM's Java tools (lcm-spy, lcm-logplayer-gui): `java -cp lcm.jar:varimp_lcm.jar
# lcm.spy.Spy` decodes telemetry, ground truth and human force by name (the wheel ships lcm.jar)
find_package(Java 11 COMPONENTS Development)
if(Java_FOUND)
  set(LCM_JAR "${VARIMP_SITE}/share/java/lcm.jar")
  set(LCM_JAVA_JAR "${CMAKE_BINARY_DIR}/share/varimp/java/varimp_lcm.jar")
  add_custom_command(
    OUTPUT ${LCM_JAVA_JAR}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${GEN}/lcm/java ${GEN}/lcm/java_classes
    COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN}/lcm/java ${GEN}/lcm/java_classes ${CMAKE_BINARY_DIR}/share/varimp/java
    COMMAND "${LCM_GEN}" -j --jpath ${GEN}/lcm/java ${LCM_TYPES}
    COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${LCM_JAR} -d ${GEN}/lcm/java_classes ${GEN}/lcm/java/varimp/*.java
    COMMAND ${Java_JAR_EXECUTABLE} cf ${LCM_JAVA_JAR} -C ${GEN}/lcm/java_classes .
    DEPENDS ${LCM_TYPES}
    COMMENT "lcm-gen + javac: the LCM types for lcm-spy (varimp_lcm.jar)")
  add_custom_target(varimp_lcm_java ALL DEPENDS ${LCM_JAVA_JAR})
  install(FILES ${LCM_JAVA_JAR} ${LCM_JAR} DESTINATION ${CMAKE_INSTALL_DATADIR}/varimp/java)
endif()

# ---- CAN protocol: C codec generated from the DBC by cantools, plus its signal table ----
set(DBC "${CMAKE_SOURCE_DIR}/firmware/protocol/varimp.dbc")
add_custom_command(
  OUTPUT ${GEN}/protocol/varimp_dbc.c ${GEN}/protocol/varimp_dbc.h ${GEN}/protocol/varimp_dbc_table.c
         ${GEN}/protocol/varimp_frames.h ${GEN}/protocol/varimp_frames.c ${GEN}/protocol/varimp_codes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN}/protocol
  COMMAND "${VARIMP_PYTHON}" -m cantools generate_c_source --use-round --database-name varimp_dbc
          -o ${GEN}/protocol ${DBC} > /dev/null
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_SOURCE_DIR}/tools
          "${VARIMP_PYTHON}" -m varimp_tools.dbc_ctable ${DBC} ${GEN}/protocol/varimp_dbc_table.c
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_SOURCE_DIR}/tools
          "${VARIMP_PYTHON}" -m varimp_tools.dbc_frames ${DBC} ${GEN}/protocol/varimp_frames.h ${GEN}/protocol/varimp_frames.c
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_SOURCE_DIR}/tools
          "${VARIMP_PYTHON}" -m varimp_tools.dbc_codes ${DBC} ${GEN}/protocol/varimp_codes.h
  DEPENDS ${DBC} ${CMAKE_SOURCE_DIR}/tools/varimp_tools/dbc_ctable.py ${CMAKE_SOURCE_DIR}/tools/varimp_tools/dbc_frames.py
          ${CMAKE_SOURCE_DIR}/tools/varimp_tools/dbc_codes.py
  COMMENT "cantools: C codec, signal table, typed frames and codes from varimp.dbc")

# ---- declared once (tools/varimp_tools/declared/NAME.toml): each generator module writes its C files into gen/ ----
set(DECLARED "${CMAKE_SOURCE_DIR}/tools/varimp_tools/declared")
function(varimp_declared toml module dir)  # the outputs follow: gen/<dir>/<file> ...
  set(outs)
  foreach(f ${ARGN})
    list(APPEND outs ${GEN}/${dir}/${f})
  endforeach()
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN}/${dir}
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_SOURCE_DIR}/tools "${VARIMP_PYTHON}" -m varimp_tools.${module} ${outs}
    DEPENDS ${DECLARED}/${toml}.toml ${DECLARED_EXTRA_${toml}} ${CMAKE_SOURCE_DIR}/tools/varimp_tools/${module}.py
    COMMENT "${dir}/${ARGV3} from declared/${toml}.toml")
endfunction()
varimp_declared(run_summary run_summary common run_summary.h run_summary.c)  # both programs' summaries
varimp_declared(plant plant_params sim plant_params.h)                      # varimp_plant's own parameters
set(DECLARED_EXTRA_panda ${DECLARED}/fr3.toml)  # the FR3 rides in the arms' header
varimp_declared(panda panda robot panda_declared.h)                         # the Panda's dof, period, limits
# the controller's config keys and the plant's scene keys: declared/<which>.toml -> gen/<dir>/<header>
function(varimp_declared_keys which dir header)
  add_custom_command(
    OUTPUT ${GEN}/${dir}/${header}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN}/${dir}
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_SOURCE_DIR}/tools "${VARIMP_PYTHON}" -m varimp_tools.config_keys
            ${which} ${GEN}/${dir}/${header}
    DEPENDS ${DECLARED}/${which}.toml ${CMAKE_SOURCE_DIR}/tools/varimp_tools/config_keys.py
    COMMENT "${dir}/${header} from declared/${which}.toml")
endfunction()
varimp_declared_keys(ctrl_config app ctrl_config_keys.hpp)  # varimp_ctrl --config
varimp_declared_keys(scene sim scene_keys.hpp)              # varimp_plant --scene

set(VARIMP_FIRMWARE ${CMAKE_CURRENT_SOURCE_DIR}/firmware)
set(VARIMP_GEN ${GEN})
include(firmware/sources.cmake)  # the module lists, shared with the cross builds (firmware/targets/)

# the generated headers every firmware module may include (the codes, the Panda's limits) ride with varimp_common,
# so they exist before anything that links it compiles
add_library(varimp_common STATIC ${VARIMP_COMMON_CORE} ${VARIMP_COMMON_HOSTED} ${GEN}/protocol/varimp_codes.h
            ${GEN}/robot/panda_declared.h)
target_include_directories(varimp_common PUBLIC firmware ${GEN})
target_compile_options(varimp_common PRIVATE ${VARIMP_STRICT})

add_library(varimp_protocol STATIC ${VARIMP_PROTOCOL_CORE})
target_include_directories(varimp_protocol PUBLIC firmware ${GEN}/protocol ${GEN})
target_link_libraries(varimp_protocol PUBLIC varimp_common m)
target_compile_options(varimp_protocol PRIVATE ${VARIMP_STRICT})

add_library(varimp_io STATIC ${VARIMP_IO_HOSTED})
target_include_directories(varimp_io PUBLIC firmware)
target_link_libraries(varimp_io PUBLIC varimp_common varimp_protocol m)
target_compile_options(varimp_io PRIVATE ${VARIMP_STRICT})

# ---- control math (C++17 subset: Eigen fixed-size types, no exceptions, no RTTI, no heap) ----
set(VARIMP_FIRMWARE_CXX -fno-exceptions -fno-rtti)
add_library(varimp_robot STATIC ${VARIMP_ROBOT_CORE})
target_include_directories(varimp_robot PUBLIC firmware)
target_link_libraries(varimp_robot PUBLIC varimp_common Eigen3::Eigen)
target_compile_options(varimp_robot PRIVATE ${VARIMP_STRICT} $<$<COMPILE_LANGUAGE:CXX>:${VARIMP_FIRMWARE_CXX}>)
add_library(varimp_laws STATIC ${VARIMP_LAWS_CORE} ${VARIMP_LAWS_HOSTED})
target_include_directories(varimp_laws PUBLIC firmware)
target_link_libraries(varimp_laws PUBLIC varimp_robot varimp_common Eigen3::Eigen)
target_compile_options(varimp_laws PRIVATE ${VARIMP_STRICT} $<$<COMPILE_LANGUAGE:CXX>:${VARIMP_FIRMWARE_CXX}>)
add_library(varimp_control STATIC ${VARIMP_CONTROL_CORE} ${VARIMP_CONTROL_HOSTED})
target_link_libraries(varimp_control PUBLIC varimp_laws)
target_compile_options(varimp_control PRIVATE ${VARIMP_STRICT})

# the simulated plant's own safety (pure C, unit-tested alone)
add_library(varimp_plant_guard STATIC sim_plant/bus/plant_guard.c sim_plant/bus/plant_node.c)
target_include_directories(varimp_plant_guard PUBLIC sim_plant/bus)
target_link_libraries(varimp_plant_guard PUBLIC varimp_protocol m)
target_compile_options(varimp_plant_guard PRIVATE ${VARIMP_STRICT})

# the plant's node for a real arm's cycle, as a shared library with a flat C interface (varimp-franka loads it
# with ctypes): the same node, guard and codec as varimp_plant, compiled position-independent from their sources
add_library(varimp_robot_link SHARED sim_plant/bridge/robot_link.c sim_plant/bus/plant_guard.c sim_plant/bus/plant_node.c
            ${VARIMP_AUTH_KEY_HOSTED} ${VARIMP_PROTOCOL_CORE} ${VARIMP_COMMON_CORE} ${GEN}/protocol/varimp_codes.h)
target_include_directories(varimp_robot_link PRIVATE sim_plant/bus firmware ${GEN}/protocol ${GEN})
target_link_libraries(varimp_robot_link PRIVATE m)
target_compile_options(varimp_robot_link PRIVATE ${VARIMP_STRICT})
set_target_properties(varimp_robot_link PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")

# every safety latch of the controller (pure; the DBC's value tables are checked against it at compile time)
add_library(varimp_supervisor STATIC ${VARIMP_SUPERVISOR_CORE})
target_link_libraries(varimp_supervisor PUBLIC varimp_robot varimp_protocol)
target_compile_options(varimp_supervisor PRIVATE ${VARIMP_STRICT})

# the controller's half of the bus protocol (pure; unit-tested alone)
add_library(varimp_ctrl_node STATIC ${VARIMP_CTRL_NODE})
target_link_libraries(varimp_ctrl_node PUBLIC varimp_supervisor varimp_protocol varimp_lcmtypes m)
target_compile_options(varimp_ctrl_node PRIVATE ${VARIMP_STRICT})

# ---- programs ----
add_executable(varimp_math firmware/app/varimp_math.cpp)
target_link_libraries(varimp_math PRIVATE varimp_robot varimp_laws)
target_compile_options(varimp_math PRIVATE ${VARIMP_STRICT})

add_executable(varimp_canprobe firmware/app/varimp_canprobe.c)
target_link_libraries(varimp_canprobe PRIVATE varimp_io varimp_protocol)
target_compile_options(varimp_canprobe PRIVATE ${VARIMP_STRICT})


# MuJoCo, the plant's second engine: its C headers and shared library from the pinned PyPI wheel in the venv
# (tools/requirements.txt: mujoco==4.0.0; Debian 12's libmujoco-dev is 2.2.2, without the site-based connect
# and the log handler the engine uses). Without it the plant builds with ODE alone and says so.
execute_process(COMMAND "${VARIMP_PYTHON}" -c "import mujoco, os; print(os.path.dirname(mujoco.__file__))"
  OUTPUT_VARIABLE VARIMP_MUJOCO_DIR OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _mj_rc)
file(GLOB VARIMP_MUJOCO_LIB "${VARIMP_MUJOCO_DIR}/libmujoco.so.*")
if(_mj_rc EQUAL 0 AND VARIMP_MUJOCO_LIB AND EXISTS "${VARIMP_MUJOCO_DIR}/include/mujoco/mujoco.h")
  list(GET VARIMP_MUJOCO_LIB 0 VARIMP_MUJOCO_LIB)
  add_library(varimp_mujoco SHARED IMPORTED)
  set_target_properties(varimp_mujoco PROPERTIES IMPORTED_LOCATION "${VARIMP_MUJOCO_LIB}"
    INTERFACE_INCLUDE_DIRECTORIES "${VARIMP_MUJOCO_DIR}/include" INTERFACE_COMPILE_DEFINITIONS VARIMP_HAVE_MUJOCO)
  set(VARIMP_ENGINE_SOURCES sim_plant/physics/mujoco_engine.cpp)
  set(VARIMP_ENGINE_LIBS varimp_mujoco)
  message(STATUS "varimp: MuJoCo engine from ${VARIMP_MUJOCO_LIB}")
else()
  message(WARNING "varimp: no mujoco wheel in ${VARIMP_PYTHON}'s venv: varimp_plant is built with ODE only (--engine mujoco refused)")
endif()

# the simulated Panda, by responsibility: physics (the engine interface, ODE and MuJoCo behind it), scene (door,
# human, fields, contact), bus (the step loop on CAN and the plant's guard)
add_library(varimp_sim STATIC sim_plant/physics/arm_model.cpp sim_plant/physics/engine.cpp sim_plant/physics/ode_engine.cpp
  ${VARIMP_ENGINE_SOURCES} sim_plant/physics/joint_friction.cpp
  sim_plant/scene/scene.cpp sim_plant/scene/scene_world.cpp sim_plant/scene/door.cpp sim_plant/scene/virtual_field.cpp
  sim_plant/scene/surface_contact.cpp sim_plant/scene/human_operator.cpp sim_plant/scene/human_practice.cpp
  sim_plant/bus/plant_io.cpp sim_plant/bus/plant_body.cpp sim_plant/bus/plant_loop.cpp ${GEN}/sim/plant_params.h)
# the generated key tables ride with the TOML reader every config and scene reader links
add_library(varimp_toml STATIC ${VARIMP_TOML_HOSTED} ${GEN}/app/ctrl_config_keys.hpp ${GEN}/sim/scene_keys.hpp)
target_include_directories(varimp_toml PUBLIC firmware ${GEN})
target_link_libraries(varimp_toml PUBLIC tomlplusplus::tomlplusplus)
target_compile_options(varimp_toml PRIVATE ${VARIMP_STRICT})
target_include_directories(varimp_sim PUBLIC sim_plant/physics sim_plant/scene sim_plant/bus)
target_link_libraries(varimp_sim PUBLIC varimp_plant_guard varimp_io varimp_protocol varimp_lcmtypes PkgConfig::ODE urdfdom::urdfdom_model console_bridge::console_bridge Eigen3::Eigen
  varimp_toml ${VARIMP_ENGINE_LIBS})
target_compile_options(varimp_sim PRIVATE ${VARIMP_STRICT})

add_executable(varimp_ctrl ${VARIMP_CTRL_PROGRAM})
target_link_libraries(varimp_ctrl PRIVATE varimp_control varimp_supervisor varimp_toml varimp_io varimp_protocol varimp_lcmtypes Eigen3::Eigen)
target_compile_options(varimp_ctrl PRIVATE ${VARIMP_STRICT})

add_executable(plant_probe tests/plant/plant_probe.cpp)
set_target_properties(plant_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
target_link_libraries(plant_probe PRIVATE varimp_sim)
target_compile_options(plant_probe PRIVATE ${VARIMP_STRICT})

add_executable(varimp_plant sim_plant/bus/varimp_plant_main.cpp)
target_link_libraries(varimp_plant PRIVATE varimp_sim)
# the data the programs find beside their bin/ (share/varimp/), in the build tree as after make install
configure_file(sim_plant/models/panda.urdf ${CMAKE_BINARY_DIR}/share/varimp/models/panda.urdf COPYONLY)
target_compile_options(varimp_plant PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${VARIMP_STRICT}> $<$<COMPILE_LANGUAGE:C>:${VARIMP_STRICT}>)

# ---- tests ----
enable_testing()
set(DBC_VECTORS "${GEN}/tests/dbc_vectors.txt")
add_custom_command(
  OUTPUT ${DBC_VECTORS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN}/tests
  COMMAND "${VARIMP_PYTHON}" ${CMAKE_SOURCE_DIR}/tests/c/gen_dbc_vectors.py ${DBC} ${DBC_VECTORS}
  DEPENDS ${DBC} ${CMAKE_SOURCE_DIR}/tests/c/gen_dbc_vectors.py
  COMMENT "cantools: codec test vectors")
add_custom_target(dbc_vectors ALL DEPENDS ${DBC_VECTORS})

function(varimp_c_test name)
  add_executable(${name} tests/c/${name}.c)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
  target_link_libraries(${name} PRIVATE PkgConfig::CMOCKA ${ARGN})
  target_compile_options(${name} PRIVATE ${VARIMP_STRICT})
  add_test(NAME ${name} COMMAND ${name})
endfunction()

varimp_c_test(test_frame_guard varimp_protocol)
varimp_c_test(test_udpmc_codec varimp_io)
varimp_c_test(test_can_uri varimp_io)
varimp_c_test(test_can_shm varimp_io)
varimp_c_test(test_can_fault varimp_io)
# needs a bus (multicast or vcan0): run by tests/bus/test_can_link.py inside tests/run_isolated.sh, not by ctest
add_executable(test_can_link_batch tests/c/test_can_link_batch.c)
set_target_properties(test_can_link_batch PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
target_link_libraries(test_can_link_batch PRIVATE PkgConfig::CMOCKA varimp_io)
target_compile_options(test_can_link_batch PRIVATE ${VARIMP_STRICT})
varimp_c_test(test_dbc_codec varimp_protocol)
varimp_c_test(test_typed_frames varimp_protocol)
varimp_c_test(test_json_text varimp_common)
add_dependencies(test_dbc_codec dbc_vectors)
set_tests_properties(test_dbc_codec PROPERTIES ENVIRONMENT "VARIMP_DBC_VECTORS=${DBC_VECTORS}")
varimp_c_test(test_lcm_memq varimp_lcmtypes)
varimp_c_test(test_panda_kinematics varimp_robot)
varimp_c_test(test_panda_limits varimp_robot)
varimp_c_test(test_lqr_gains varimp_laws)
varimp_c_test(test_energy_tank varimp_laws)
varimp_c_test(test_cartesian_impedance varimp_laws)
varimp_c_test(test_output_chain varimp_laws)
varimp_c_test(test_guided_laws varimp_laws)
varimp_c_test(test_door_step varimp_control)
target_include_directories(test_door_step PRIVATE tests/c)
varimp_c_test(test_door_task varimp_control)
varimp_c_test(test_guided_step varimp_control)
varimp_c_test(test_supervisor varimp_supervisor)
varimp_c_test(test_ctrl_node varimp_ctrl_node)
varimp_c_test(test_cmac varimp_protocol)
varimp_c_test(test_frame_auth varimp_protocol)
varimp_c_test(test_plant_guard varimp_plant_guard)
varimp_c_test(test_plant_node varimp_plant_guard)
target_include_directories(test_guided_step PRIVATE tests/c)
target_sources(test_guided_laws PRIVATE tests/c/guided_sim.c)
target_include_directories(test_guided_laws PRIVATE tests/c)

# Fuzz targets (tests/fuzz): a replay driver for each, built with the project's compiler, replays the seed
# corpus in ctest; with VARIMP_FUZZ (clang) the same source links against libFuzzer for make fuzz.
function(varimp_fuzz_target name src)
  foreach(kind replay fuzz)
    if(kind STREQUAL "fuzz" AND NOT VARIMP_FUZZ)
      continue()
    endif()
    set(target ${name}_${kind})
    add_executable(${target} tests/fuzz/${src})
    set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/fuzz")
    target_link_libraries(${target} PRIVATE ${ARGN})
    target_compile_options(${target} PRIVATE ${VARIMP_STRICT})
    if(kind STREQUAL "replay")
      target_sources(${target} PRIVATE tests/fuzz/replay_main.c)
      add_test(NAME ${name}_corpus COMMAND ${target} ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus/${name})
    else()
      target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    endif()
  endforeach()
endfunction()
varimp_fuzz_target(fuzz_frame fuzz_frame.c varimp_protocol)
varimp_fuzz_target(fuzz_udpmc fuzz_udpmc.c varimp_io)
varimp_fuzz_target(fuzz_gmr_model fuzz_gmr_model.c varimp_laws)
varimp_fuzz_target(fuzz_ctrl_config fuzz_ctrl_config.cpp varimp_toml varimp_control Eigen3::Eigen)
foreach(kind replay fuzz)
  if(TARGET fuzz_ctrl_config_${kind})
    target_sources(fuzz_ctrl_config_${kind} PRIVATE ${VARIMP_CTRL_CONFIG})
  endif()
endforeach()

add_executable(lcm_telemetry_pub tests/c/lcm_telemetry_pub.c)
set_target_properties(lcm_telemetry_pub PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
target_link_libraries(lcm_telemetry_pub PRIVATE varimp_lcmtypes)
target_compile_options(lcm_telemetry_pub PRIVATE ${VARIMP_STRICT})

# LD_PRELOAD shim that lets Debian's User-Mode Linux start on hosts with a large XSAVE area (AMX);
# used by tests/uml/run_in_uml.sh. Never sanitized: it is loaded into linux.uml.
if(NOT VARIMP_SANITIZE)
  add_library(ptrace_xstate_shim SHARED tests/uml/ptrace_xstate_shim.c)
  set_target_properties(ptrace_xstate_shim PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY "${CMAKE_SOURCE_DIR}/build/uml")
  target_compile_options(ptrace_xstate_shim PRIVATE -Wall -Wextra -Werror)
  target_link_libraries(ptrace_xstate_shim PRIVATE dl)
endif()

# ---- benchmarks (make bench) ----
add_executable(bench_codec tests/bench/bench_codec.c)
set_target_properties(bench_codec PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench")
target_link_libraries(bench_codec PRIVATE varimp_protocol varimp_io)
target_compile_options(bench_codec PRIVATE ${VARIMP_STRICT})
add_executable(bench_laws tests/bench/bench_laws.c)
set_target_properties(bench_laws PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench")
target_link_libraries(bench_laws PRIVATE varimp_control)
target_compile_options(bench_laws PRIVATE ${VARIMP_STRICT})

# ---- make install PREFIX=...: the programs and the data they find beside their bin/ ----
install(TARGETS varimp_ctrl varimp_plant varimp_canprobe varimp_math RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(VARIMP_ENGINE_LIBS)  # the plant's MuJoCo beside the programs, found by its RPATH (not the venv's)
  install(FILES ${VARIMP_MUJOCO_LIB} DESTINATION ${CMAKE_INSTALL_LIBDIR}/varimp)
  set_target_properties(varimp_plant PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}/varimp")
endif()
install(TARGETS varimp_robot_link LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})  # varimp-franka
install(FILES firmware/protocol/varimp.dbc DESTINATION ${CMAKE_INSTALL_DATADIR}/varimp)
install(FILES sim_plant/models/panda.urdf DESTINATION ${CMAKE_INSTALL_DATADIR}/varimp/models)
install(DIRECTORY firmware/app/configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/varimp/configs FILES_MATCHING PATTERN "*.toml")
install(DIRECTORY sim_plant/scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/varimp/scenes FILES_MATCHING PATTERN "*.toml")
install(DIRECTORY lcm_types/ DESTINATION ${CMAKE_INSTALL_DATADIR}/varimp/lcm_types FILES_MATCHING PATTERN "*.lcm")
install(DIRECTORY ${GEN}/lcm/c/ ${GEN}/lcm/cpp/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/varimp/lcm)
install(FILES docs/varimp-ctrl.service DESTINATION ${CMAKE_INSTALL_DATADIR}/varimp/systemd)

# a Debian package of the same (make deb)
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME varimp)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "varimp developers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "variable-impedance controller and simulated plant for the Franka Emika Panda on CAN")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_PACKAGING_INSTALL_PREFIX /opt/varimp)
set(CPACK_OUTPUT_FILE_PREFIX ${CMAKE_BINARY_DIR}/packages)
include(CPack)

# ---- Cortex-M7 check, host side: the golden vectors the target replays (make cross-m7) ----
add_executable(golden_gen tests/m7/golden_gen.cpp tests/m7/golden_sets.c ${VARIMP_CTRL_MODES} ${VARIMP_CTRL_CONFIG})
set_target_properties(golden_gen PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
target_include_directories(golden_gen PRIVATE tests/m7)
target_link_libraries(golden_gen PRIVATE varimp_control varimp_supervisor varimp_toml varimp_protocol varimp_lcmtypes Eigen3::Eigen)
target_compile_options(golden_gen PRIVATE ${VARIMP_STRICT})
