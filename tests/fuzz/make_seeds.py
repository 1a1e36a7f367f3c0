"""Writes the seed corpora of the fuzz targets into tests/fuzz/corpus/<target>/ (committed; regenerate with
`python tests/fuzz/make_seeds.py`): valid inputs of every kind the parsers take, plus a few near misses.
  fuzz_frame:       every DBC message encoded by cantools, sealed with varimp's CRC and counter (fuzz_frame.c's
                    input layout), and the same with a bad CRC, a wrong length and an unknown ID
  fuzz_udpmc:       python-can's own udp_multicast datagrams (pack_message): classic, FD, extended, remote, error
  fuzz_gmr_model:   GMR model files written by tools/varimp_tools/gmr_model.py from scikit-learn fits
  fuzz_ctrl_config: the shipped configurations, the default one, and a door one"""

import pathlib
import shutil
import struct

import can
import cantools
import numpy as np
from can.interfaces.udp_multicast.utils import pack_message
from sklearn.mixture import GaussianMixture

ROOT = pathlib.Path(__file__).resolve().parents[2]
from varimp_tools import gmr_model, protocol  # noqa: E402  (installed in the venv by make)

OUT = ROOT / "tests" / "fuzz" / "corpus"


def sealed(frame_id, data, counter):
    return protocol.seal(frame_id, data, counter)


def frame_seed(flags, frame_id, data):
    return bytes([flags]) + struct.pack("<H", frame_id) + bytes([len(data)]) + data


def write(target, name, blob):
    d = OUT / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(blob if isinstance(blob, bytes) else blob.encode())


def frames():
    db = cantools.database.load_file(str(ROOT / "firmware" / "protocol" / "varimp.dbc"))
    for m in db.messages:
        values = {
            s.name: (s.minimum + s.maximum) / 2 if s.minimum is not None and s.maximum is not None else 0
            for s in m.signals
        }
        values = {
            k: (int(v) if m.get_signal_by_name(k).scale == 1 and m.get_signal_by_name(k).offset == 0 else v)
            for k, v in values.items()
        }
        raw = bytearray(m.encode(values, strict=False, padding=True))
        fd = 1 if m.is_fd else 0
        for counter in (0, 1, 255):
            write("fuzz_frame", f"{m.name}_{counter}", frame_seed(fd, m.frame_id, sealed(m.frame_id, raw, counter)))
        good = bytearray(sealed(m.frame_id, raw, 7))
        good[0] ^= 0xFF
        write("fuzz_frame", f"{m.name}_bad_crc", frame_seed(fd, m.frame_id, bytes(good)))
        write("fuzz_frame", f"{m.name}_short", frame_seed(fd, m.frame_id, sealed(m.frame_id, raw, 3)[:-1]))
        write("fuzz_frame", f"{m.name}_sealed_by_target", frame_seed(fd | 4, m.frame_id, bytes(raw)))
    write("fuzz_frame", "unknown_id", frame_seed(0, 0x555, sealed(0x555, bytes(8), 0)))


def datagrams():
    msgs = {
        "classic": can.Message(arbitration_id=0x100, data=bytes(range(8)), is_extended_id=False),
        "fd": can.Message(
            arbitration_id=0x110, data=bytes(range(64)), is_extended_id=False, is_fd=True, bitrate_switch=True
        ),
        "extended": can.Message(arbitration_id=0x1ABCDE, data=b"\x01\x02", is_extended_id=True),
        "remote": can.Message(arbitration_id=0x10, is_remote_frame=True, dlc=0, is_extended_id=False),
        "error": can.Message(arbitration_id=0, is_error_frame=True, is_extended_id=False),
        "empty": can.Message(arbitration_id=0x7FF, data=b"", is_extended_id=False),
    }
    for name, m in msgs.items():
        m.timestamp = 1.25
        write("fuzz_udpmc", name, pack_message(m))


def models():
    rng = np.random.default_rng(3)
    for D, K in ((3, 2), (1, 1), (2, 4)):
        X = rng.normal(size=(400, D + 6))
        X[:, D:] = 0.3 * X[:, D:] + 0.8  # positive Cholesky diagonals on average
        gmm = GaussianMixture(K, covariance_type="full", random_state=0).fit(X)
        model = gmr_model.from_sklearn(gmm, [f"in{i}" for i in range(D)])
        write("fuzz_gmr_model", f"d{D}_k{K}.gmr", gmr_model.dumps(model))


def configs():
    for p in sorted((ROOT / "firmware" / "app" / "configs").glob("*.toml")):
        shutil.copy(p, OUT / "fuzz_ctrl_config" / p.name)
    write("fuzz_ctrl_config", "empty.toml", "")
    write(
        "fuzz_ctrl_config",
        "door.toml",
        '[controller]\nmode = "door"\n[door]\ncase = 3\nradius_m = 0.3\n'
        "case3_cds = [0.6, 0, 0, 0, 0.6, 0, 0, 0, 0.6]\n",
    )
    write("fuzz_ctrl_config", "damping.toml", '[controller]\nmode = "damping"\n[damping]\ndamping_Nms_rad = 3.0\n')


if __name__ == "__main__":
    (OUT / "fuzz_ctrl_config").mkdir(parents=True, exist_ok=True)
    frames()
    datagrams()
    models()
    configs()
    print(f"make_seeds: {sum(1 for _ in OUT.rglob('*') if _.is_file())} seeds in {OUT}")
