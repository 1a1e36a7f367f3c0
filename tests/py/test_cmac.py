"""The firmware's AES-CMAC (firmware/protocol/cmac.c, here through the shared library varimp-franka loads,
which carries the protocol's sources) against Python's cryptography (pinned): RFC 4493's four examples, and
random keys and messages of every length from 0 to 80 bytes (an authenticated frame's ID, payload and freshness
fit in 74)."""

import ctypes
import random

from cryptography.hazmat.primitives import cmac
from cryptography.hazmat.primitives.ciphers import algorithms

from varimp_tools import locations

LIB = ctypes.CDLL(str(locations.library("varimp_robot_link")))
CONTEXT_BYTES = 4096  # room for a vi_cmac (round table 1 KiB, S-box, round keys, K1, K2: 1,488 bytes)


def firmware_cmac(key, msg):
    ctx = ctypes.create_string_buffer(CONTEXT_BYTES)
    LIB.vi_cmac_init(ctx, key)
    mac = ctypes.create_string_buffer(16)
    LIB.vi_cmac_compute(ctx, msg, ctypes.c_size_t(len(msg)), mac)
    return mac.raw


def reference_cmac(key, msg):
    c = cmac.CMAC(algorithms.AES(key))
    c.update(msg)
    return c.finalize()


def test_rfc4493_examples():
    key = bytes.fromhex("2b7e151628aed2a6abf7158809cf4f3c")
    msg = bytes.fromhex(
        "6bc1bee22e409f96e93d7e117393172aae2d8a571e03ac9c9eb76fac45af8e51"
        "30c81c46a35ce411e5fbc1191a0a52eff69f2445df4f9b17ad2b417be66c3710"
    )
    for n, want in (
        (0, "bb1d6929e95937287fa37d129b756746"),
        (16, "070a16b46b4d4144f79bdd9dd04a287c"),
        (40, "dfa66747de9ae63030ca32611497c827"),
        (64, "51f0bebf7e3b9d92fc49741779363cfe"),
    ):
        assert firmware_cmac(key, msg[:n]).hex() == want == reference_cmac(key, msg[:n]).hex()


def test_random_keys_and_messages_match_cryptography():
    rng = random.Random(20261222)
    for n in list(range(81)) * 3:
        key, msg = rng.randbytes(16), rng.randbytes(n)
        assert firmware_cmac(key, msg) == reference_cmac(key, msg), (key.hex(), msg.hex())


def test_a_changed_bit_changes_the_mac():
    rng = random.Random(7)
    key, msg = rng.randbytes(16), bytearray(rng.randbytes(74))
    mac = firmware_cmac(key, bytes(msg))
    for bit in range(0, 74 * 8, 37):
        msg[bit // 8] ^= 1 << (bit % 8)
        assert firmware_cmac(key, bytes(msg)) != mac
        msg[bit // 8] ^= 1 << (bit % 8)
