"""Authenticated frames in Python, as firmware/protocol/frame_auth.h defines them: each frame is followed by an
AuthTag (varimp.dbc) with the freshness (Session << 32 | Count) and the first 8 bytes of AES-128-CMAC over the
frame's ID (2 bytes little-endian), its bytes, Session and Count (4 bytes little-endian each). The CMAC is
`cryptography`'s, independent of the firmware's AES.

A tool that sends frames (varimp-push) takes the plant's Session from the first authentic JointState it hears
(Auth.observe) and counts from the latest one, so it is ahead of whatever it or its predecessor sent before.
    varimp-keygen FILE      writes a new key (16 random bytes, owner-only) for --auth-key"""

import argparse
import os
import stat
import sys

from cryptography.hazmat.primitives.ciphers import algorithms
from cryptography.hazmat.primitives.cmac import CMAC

from varimp_tools import add_version, protocol

KEY_BYTES = 16
MAC_BYTES = 8


class KeyFileError(ValueError):
    """A key file that cannot serve: the message names the file and what is wrong."""


def load_key(path):
    """The 16 bytes of an --auth-key file, refused (KeyFileError) unless a regular file of exactly 16 bytes that
    only its owner can read or write; the key's bytes never appear in a message."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_CLOEXEC)
    except OSError as e:
        raise KeyFileError(f"--auth-key {path}: {e.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise KeyFileError(f"--auth-key {path}: not a regular file")
        if st.st_mode & 0o077:
            raise KeyFileError(
                f"--auth-key {path}: readable or writable by others than its owner "
                f"(mode {stat.S_IMODE(st.st_mode):04o}): chmod 600 it"
            )
        if st.st_size != KEY_BYTES:
            raise KeyFileError(
                f"--auth-key {path}: {st.st_size} bytes; a key is exactly {KEY_BYTES} (make one with varimp-keygen)"
            )
        return os.read(fd, KEY_BYTES)
    finally:
        os.close(fd)


def mac(key, frame_id, data, session, count):
    """The tag's 8 bytes for frame (frame_id, data) with this freshness."""
    c = CMAC(algorithms.AES(key))
    c.update(frame_id.to_bytes(2, "little") + bytes(data) + session.to_bytes(4, "little") + count.to_bytes(4, "little"))
    return c.finalize()[:MAC_BYTES]


class Auth:
    """One node's authentication: the Session (own, or taken from the first authentic JointState), the counts it
    sent per ID, and the frames it holds for their tags (observe). Frames are (frame_id, bytes)."""

    def __init__(self, key, session=None, db=None):
        self.key, self.db = key, db or protocol.load_dbc()
        self.own = session is not None
        self.session = session
        self.tag_msg = self.db.get_message_by_name("AuthTag")
        self.state_id = self.db.get_message_by_name("JointState").frame_id
        self.plant_count = 0
        self.sent, self.taken, self.held = {}, {}, {}
        self.tag_counter = 0
        self.stats = {"tags_ok": 0, "bad_mac": 0, "stale": 0}

    def tag(self, frame_id, data):
        """The AuthTag's (frame_id, bytes) that goes out right after frame (frame_id, data). RuntimeError before
        the Session is known."""
        if self.session is None:
            raise RuntimeError("no authentication session yet: no authentic JointState heard")
        count = self.sent.get(frame_id, 0) + 1
        if not self.own:
            count = max(count, self.plant_count)
        if count >= 1 << 32:
            raise RuntimeError("the session's counts are used up")
        m = mac(self.key, frame_id, data, self.session, count)
        values = {
            "ProtectedCounter": data[2],
            "ProtectedId": frame_id,
            "Session": self.session,
            "Count": count,
            "MacLo": int.from_bytes(m[:4], "little"),
            "MacHi": int.from_bytes(m[4:], "little"),
        }
        payload = protocol.encode(self.db, "AuthTag", values, self.tag_counter)
        self.tag_counter = (self.tag_counter + 1) % 256
        self.sent[frame_id] = count
        if self.own and frame_id == self.state_id:
            self.plant_count = count
        return self.tag_msg.frame_id, payload

    def observe(self, frame_id, data):
        """A frame from the bus: held until its tag, whose check returns the frame (frame_id, bytes) it
        authenticates, or None (held, refused, or of no concern). Takes the Session from the first authentic
        JointState and follows the latest one's Count."""
        if frame_id != self.tag_msg.frame_id:
            self.held[frame_id] = bytes(data)
            return None
        if not protocol.crc_ok(frame_id, data):
            return None
        t = self.tag_msg.decode(bytes(data), scaling=False)
        pid, count, session = int(t["ProtectedId"]), int(t["Count"]), int(t["Session"])
        frame = self.held.pop(pid, None)
        want = int(t["MacLo"]).to_bytes(4, "little") + int(t["MacHi"]).to_bytes(4, "little")
        if frame is None or frame[2] != int(t["ProtectedCounter"]) or mac(self.key, pid, frame, session, count) != want:
            self.stats["bad_mac"] += 1
            return None
        if self.session is None and pid == self.state_id:
            self.session = session
        if session != self.session or count <= self.taken.get(pid, 0):
            self.stats["stale"] += 1
            return None
        self.taken[pid] = count
        if pid == self.state_id:
            self.plant_count = max(self.plant_count, count)
        self.stats["tags_ok"] += 1
        return pid, frame


def write_key(path):
    """A new key in a new file, created owner-only (never over an existing file)."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o600)
    try:
        os.write(fd, os.urandom(KEY_BYTES))
    finally:
        os.close(fd)


def keygen(argv=None):
    ap = argparse.ArgumentParser(
        prog="varimp-keygen",
        description="Write a new --auth-key file: 16 random bytes (AES-128) from the OS, mode 0600, never over an "
        "existing file. Every node of one bus (varimp_ctrl, varimp_plant, varimp-push, ...) needs the same file.",
    )
    add_version(ap)
    ap.add_argument("file", help="the key file to create")
    a = ap.parse_args(argv)
    try:
        write_key(a.file)
    except OSError as e:
        print(f"varimp-keygen: {a.file}: {e.strerror}", file=sys.stderr)
        return 1
    print(f"varimp-keygen: wrote {a.file} (16 bytes, mode 0600)")
    return 0


if __name__ == "__main__":
    sys.exit(keygen())
