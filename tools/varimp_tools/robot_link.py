"""The plant's node for a real arm's cycle (sim_plant/bridge/robot_link.h), loaded from its shared library with
ctypes: the same lock-step node, plant guard (torque and rate limits, watchdog, EmergencyStop and release) and
frame codec varimp_plant runs, so the bridge to a Franka arm keeps the plant's rules without a second copy of
them. Units: rad, rad/s, Nm, N, s."""

import ctypes
import math
import os

from varimp_tools import locations

DOF = 7
COMMAND, START, BRAKED = 1, 2, 3  # the kinds of a step's wait
FRAME_COMMAND, FRAME_ESTOP, FRAME_WRENCH = 1, 2, 3
REPEAT_STATE, WAIT_OVER = 1, 2

_D7 = ctypes.c_double * DOF
_D6 = ctypes.c_double * 6
_BYTES = ctypes.c_uint8 * 64


class LinkError(RuntimeError):
    """The library is missing or refused its parameters."""


def _signatures(lib):
    vp, d, ll, u32p, u8p, up = (
        ctypes.c_void_p,
        ctypes.c_double,
        ctypes.c_long,
        ctypes.POINTER(ctypes.c_uint32),
        ctypes.POINTER(ctypes.c_uint8),
        ctypes.POINTER(ctypes.c_uint),
    )
    table = {
        "vi_robot_link_size": (ctypes.c_size_t, []),
        "vi_robot_link_robot_error_bit": (ctypes.c_uint, []),
        "vi_robot_link_init": (ctypes.c_int, [vp, _D7, d, d, d, d, d, d]),
        "vi_robot_link_begin": (ctypes.c_int, [vp, ll, d]),
        "vi_robot_link_slice_us": (ctypes.c_longlong, [vp, d]),
        "vi_robot_link_on_frame": (
            ctypes.c_int,
            [vp, ctypes.c_uint32, ctypes.c_int, u8p, ctypes.c_uint, ctypes.POINTER(ctypes.c_int)],
        ),
        "vi_robot_link_on_silence": (ctypes.c_int, [vp, d]),
        "vi_robot_link_end": (ctypes.c_int, [vp, d]),
        "vi_robot_link_answered": (ctypes.c_int, [vp, ll]),
        "vi_robot_link_torque": (ctypes.c_int, [vp, _D7]),
        "vi_robot_link_faults": (ctypes.c_uint, [vp]),
        "vi_robot_link_state_frame": (ctypes.c_int, [vp, ll, _D7, _D7, _D7, u32p, u8p, up]),
        "vi_robot_link_status_frame": (ctypes.c_int, [vp, ll, ctypes.c_uint, u32p, u8p, up]),
        "vi_robot_link_wrench_frame": (ctypes.c_int, [vp, _D6, u32p, u8p, up]),
        "vi_robot_link_auth": (ctypes.c_int, [vp, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_size_t]),
        "vi_robot_link_tag_frame": (ctypes.c_int, [vp, ctypes.c_uint32, u8p, ctypes.c_uint, u32p, u8p, up]),
        "vi_robot_link_auth_counts": (None, [vp, ctypes.POINTER(ctypes.c_uint64)]),
    }
    for name, (res, args) in table.items():
        f = getattr(lib, name)
        f.restype, f.argtypes = res, args


class RobotLink:
    """One arm's link: init with the arm's limits and the cycle's timing, then per step begin -> frames ->
    silence -> end -> torque (robot_link.h says what each does)."""

    def __init__(self, tau_max_Nm, rate_max_Nm_s, dt_s, watchdog_s, budget_s, startup_s, repeat_s=0.01, path=None):
        path = path or locations.library("varimp_robot_link")
        try:
            self._lib = ctypes.CDLL(str(path))
        except OSError as e:
            raise LinkError(f"{path}: cannot load the robot link ({e}; build it with make)") from e
        _signatures(self._lib)
        self._mem = ctypes.create_string_buffer(self._lib.vi_robot_link_size() + 16)
        self._p = ctypes.c_void_p((ctypes.addressof(self._mem) + 15) & ~15)
        numbers = [*tau_max_Nm, rate_max_Nm_s, dt_s, watchdog_s, budget_s, startup_s, repeat_s]
        if len(tau_max_Nm) != DOF or not all(math.isfinite(x) and x > 0 for x in numbers):
            raise LinkError(f"robot link: limits and times must be {DOF} torques and positive, finite numbers")
        if self._lib.vi_robot_link_init(
            self._p, _D7(*tau_max_Nm), rate_max_Nm_s, dt_s, watchdog_s, budget_s, startup_s, repeat_s
        ):
            raise LinkError("robot link: a parameter is out of range")
        self.robot_error_bit = self._lib.vi_robot_link_robot_error_bit()
        self.authenticated = False
        self._id, self._data, self._len = ctypes.c_uint32(), _BYTES(), ctypes.c_uint()

    def begin(self, k, now_s):
        return self._lib.vi_robot_link_begin(self._p, k, now_s)

    def slice_s(self, now_s):
        return self._lib.vi_robot_link_slice_us(self._p, now_s) * 1e-6

    def on_frame(self, frame_id, data, fd=True):
        """(what the frame was, whether step k's wait is over); fd: a CAN FD frame."""
        over = ctypes.c_int()
        buf = (ctypes.c_uint8 * max(1, len(data))).from_buffer_copy(bytes(data) or b"\0")
        what = self._lib.vi_robot_link_on_frame(self._p, frame_id, int(fd), buf, len(data), ctypes.byref(over))
        return what, bool(over.value)

    def on_silence(self, now_s):
        return self._lib.vi_robot_link_on_silence(self._p, now_s)

    def end(self, now_s):
        return bool(self._lib.vi_robot_link_end(self._p, now_s))

    def answered(self, k):
        return bool(self._lib.vi_robot_link_answered(self._p, k))

    def torque(self):
        """(the torque to apply [Nm], braked)."""
        tau = _D7()
        braked = self._lib.vi_robot_link_torque(self._p, tau)
        return list(tau), bool(braked)

    def faults(self):
        return self._lib.vi_robot_link_faults(self._p)

    def authenticate(self, key_path):
        """Authenticated frames (--auth-key): the arm's side draws the session; LinkError naming the file."""
        why = ctypes.create_string_buffer(512)
        if self._lib.vi_robot_link_auth(self._p, os.fsencode(key_path), why, len(why)):
            raise LinkError(why.value.decode())
        self.authenticated = True

    def tag(self, frame):
        """The AuthTag (id, bytes) that follows frame (id, bytes) on the bus."""
        frame_id, data = frame
        buf = (ctypes.c_uint8 * len(data)).from_buffer_copy(bytes(data))
        rc = self._lib.vi_robot_link_tag_frame(self._p, frame_id, buf, len(data), *self._out())
        if rc:
            raise LinkError(f"robot link: no tag for frame 0x{frame_id:x} (code {rc})")
        return self._id.value, bytes(self._data[: self._len.value])

    def auth_counts(self):
        """(frames refused by their tags, stops that acted without one)."""
        counts = (ctypes.c_uint64 * 2)()
        self._lib.vi_robot_link_auth_counts(self._p, counts)
        return int(counts[0]), int(counts[1])

    def _out(self):
        """Where a frame's id, bytes and length are written."""
        return ctypes.byref(self._id), self._data, ctypes.byref(self._len)

    def _frame(self, rc, what):
        if rc:
            raise LinkError(f"robot link: packing {what} failed (codec error {rc})")
        return self._id.value, bytes(self._data[: self._len.value])

    def state_frame(self, k, q_rad, dq_rad_s, tau_J_Nm):
        out = self._out()
        rc = self._lib.vi_robot_link_state_frame(self._p, k, _D7(*q_rad), _D7(*dq_rad_s), _D7(*tau_J_Nm), *out)
        return self._frame(rc, "JointState")

    def status_frame(self, k, robot_faults=0):
        out = self._out()
        return self._frame(self._lib.vi_robot_link_status_frame(self._p, k, robot_faults, *out), "PlantStatus")

    def wrench_frame(self, O_F_ext):
        out = self._out()
        return self._frame(self._lib.vi_robot_link_wrench_frame(self._p, _D6(*O_F_ext), *out), "FtWrench")
