# The controller's sources, one list per module, for every build of it: the host (CMakeLists.txt), arm64 Linux
# (targets/aarch64) and the Cortex-M7 core (targets/m7). A file added here is built by all that take its list,
# so a target cannot fall behind the host (arm64 once missed io/can_shm.c and stopped linking).
#   *_CORE: pure control code, for any target (no heap, no files, no sockets)
#   *_HOSTED: what needs an operating system (file loaders, heap-backed tables, sockets, options, real time)
# Set VARIMP_FIRMWARE (this folder) and VARIMP_GEN (the host build's generated sources) before including it.
if(NOT VARIMP_FIRMWARE OR NOT DEFINED VARIMP_GEN)
  message(FATAL_ERROR "firmware/sources.cmake: set VARIMP_FIRMWARE and VARIMP_GEN first")
endif()
set(_vf ${VARIMP_FIRMWARE})

set(VARIMP_COMMON_CORE ${_vf}/common/vi_error.c ${_vf}/common/vi_loop_stats.c)
set(VARIMP_COMMON_HOSTED ${_vf}/common/vi_args.c ${_vf}/common/vi_realtime.c ${VARIMP_GEN}/common/run_summary.c)
set(VARIMP_TOML_HOSTED ${_vf}/common/toml_keys.cpp)
set(VARIMP_ROBOT_CORE ${_vf}/robot/panda_kinematics.cpp ${_vf}/robot/panda_dynamics.cpp ${_vf}/robot/panda_limits.c)
set(VARIMP_LAWS_CORE ${_vf}/laws/lqr_gains.cpp ${_vf}/laws/gmr.cpp ${_vf}/laws/energy_tank.c ${_vf}/laws/cartesian_impedance.cpp
    ${_vf}/laws/output_chain.c ${_vf}/laws/guided_laws.c)
set(VARIMP_LAWS_HOSTED ${_vf}/laws/gmr_model.c ${_vf}/laws/ilc_heap.c)
set(VARIMP_PROTOCOL_CORE ${VARIMP_GEN}/protocol/varimp_dbc.c ${VARIMP_GEN}/protocol/varimp_dbc_table.c
    ${VARIMP_GEN}/protocol/varimp_frames.c ${_vf}/protocol/dbc_table.c ${_vf}/protocol/frame_guard.c ${_vf}/protocol/frame_codec.c
    ${_vf}/protocol/cmac.c ${_vf}/protocol/frame_auth.c)
set(VARIMP_SUPERVISOR_CORE ${_vf}/core/supervisor.c)
set(VARIMP_CONTROL_CORE ${_vf}/core/door_step.c ${_vf}/core/door_task.c ${_vf}/core/door_mode.c ${_vf}/core/guided_step.c)
set(VARIMP_CONTROL_HOSTED ${_vf}/app/guided_heap.c)
# the --auth-key file and the session's draw (also varimp-franka's robot link, which has no CAN link of its own)
set(VARIMP_AUTH_KEY_HOSTED ${_vf}/io/auth_key.c)
set(VARIMP_IO_HOSTED ${VARIMP_AUTH_KEY_HOSTED} ${_vf}/io/auth_link.c ${_vf}/io/can_link.c ${_vf}/io/can_fault.c ${_vf}/io/can_socketcan.c ${_vf}/io/can_udpmc.c ${_vf}/io/can_shm.c ${_vf}/io/udpmc_codec.c)
# the controller's node, the protocol's rules (pure, but it fills LCM's telemetry type: hosted targets only)
set(VARIMP_CTRL_NODE ${_vf}/core/ctrl_node.c)
set(VARIMP_CTRL_CONFIG ${_vf}/app/ctrl_config.cpp)  # the config file's reader (also fuzzed)
set(VARIMP_CTRL_MODES ${_vf}/app/ctrl_modes.cpp)    # config -> the modes' parameters (also golden_gen's)
set(VARIMP_CTRL_PROGRAM ${_vf}/app/varimp_ctrl.cpp ${_vf}/app/ctrl_cli.cpp ${VARIMP_CTRL_MODES} ${VARIMP_CTRL_CONFIG} ${VARIMP_CTRL_NODE})

# varimp_ctrl whole: every module, core and hosted
set(VARIMP_CTRL_ALL ${VARIMP_CTRL_PROGRAM} ${VARIMP_TOML_HOSTED} ${VARIMP_CONTROL_CORE} ${VARIMP_CONTROL_HOSTED}
    ${VARIMP_SUPERVISOR_CORE} ${VARIMP_LAWS_CORE} ${VARIMP_LAWS_HOSTED} ${VARIMP_ROBOT_CORE} ${VARIMP_PROTOCOL_CORE}
    ${VARIMP_IO_HOSTED} ${VARIMP_COMMON_CORE} ${VARIMP_COMMON_HOSTED})
unset(_vf)
