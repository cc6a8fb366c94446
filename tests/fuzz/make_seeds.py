#!/usr/bin/env python3
"""Writes the generated seed files of the fuzz harnesses (scripts/fuzz.sh):

  tests/fuzz/wav_seeds/    small audio files: hand-built RIFF/WAVE headers (PCM 8/16/24/32, float,
                           WAVE_FORMAT_EXTENSIBLE, a truncated data chunk) and, through libsndfile
                           (ctypes, when it loads), u-law, A-law, AIFF, AU, CAF, W64, FLAC, Ogg Vorbis
  tests/fuzz/model_seeds/  small model, prior and FGD model files: the headers of the repository's
                           tests/data/compat/demo.* files (too big to be seeds themselves) with their
                           learned-state sections replaced by a few bytes, plus hand-made variants
                           (model format version 1, one feature with a training state)

Run from the repository root: python3 tests/fuzz/make_seeds.py. The output is deterministic; the
other seed folders (tokens, config, vec, index) hold hand-written files.
"""
import ctypes
import ctypes.util
import json
import math
import os
import struct
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
WAV = os.path.join(ROOT, "tests/fuzz/wav_seeds")
MODEL = os.path.join(ROOT, "tests/fuzz/model_seeds")


def tone(n, rate, freq=440.0, amp=0.5):
    return [amp * math.sin(2 * math.pi * freq * i / rate) for i in range(n)]


def riff(fmt_chunk, data, extra_chunks=b"", riff_size=None, data_size=None):
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt_chunk)) + fmt_chunk + extra_chunks
    body += b"data" + struct.pack("<I", len(data) if data_size is None else data_size) + data
    return b"RIFF" + struct.pack("<I", len(body) if riff_size is None else riff_size) + body


def fmt(tag, channels, rate, bits):
    align = channels * bits // 8
    return struct.pack("<HHIIHH", tag, channels, rate, rate * align, align, bits)


def pcm(samples, bits):
    out = bytearray()
    for x in samples:
        if bits == 8:
            out += struct.pack("<B", max(0, min(255, int(round(x * 127)) + 128)))
        elif bits == 16:
            out += struct.pack("<h", int(round(x * 32767)))
        elif bits == 24:
            out += int(round(x * 8388607)).to_bytes(3, "little", signed=True)
        else:
            out += struct.pack("<i", int(round(x * 2147483647)))
    return bytes(out)


def write(folder, name, data):
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def wav_seeds():
    s = tone(160, 16000)
    write(WAV, "pcm16_mono_16k.wav", riff(fmt(1, 1, 16000, 16), pcm(s, 16)))
    stereo = [v for x in tone(100, 8000) for v in (x, -0.5 * x)]
    write(WAV, "pcm8_stereo_8k.wav", riff(fmt(1, 2, 8000, 8), pcm(stereo, 8)))
    write(WAV, "pcm24_mono_44k.wav", riff(fmt(1, 1, 44100, 24), pcm(tone(120, 44100), 24)))
    write(WAV, "pcm32_mono_48k.wav", riff(fmt(1, 1, 48000, 32), pcm([1.0, -1.0] + tone(60, 48000), 32)))
    floats = struct.pack("<%df" % 64, *([2.0, -3.0] + tone(62, 24000)))
    fact = b"fact" + struct.pack("<II", 4, 64)
    write(WAV, "float32_mono_24k.wav", riff(fmt(3, 1, 24000, 32), floats, extra_chunks=fact))
    doubles = struct.pack("<%dd" % 32, *tone(32, 22050))
    write(WAV, "float64_mono_22k.wav", riff(fmt(3, 1, 22050, 64), doubles))
    # WAVE_FORMAT_EXTENSIBLE, 3 channels, PCM subformat GUID.
    guid = bytes.fromhex("0100000000001000800000aa00389b71")
    ext = fmt(0xFFFE, 3, 16000, 16) + struct.pack("<HHI", 22, 16, 0x7) + guid
    three = [v for x in tone(40, 16000) for v in (x, x / 2, -x)]
    write(WAV, "extensible_3ch_16k.wav", riff(ext, pcm(three, 16)))
    # Data chunk announcing more than present (truncated file), and an odd byte count.
    write(WAV, "truncated_pcm16.wav", riff(fmt(1, 1, 16000, 16), pcm(tone(50, 16000), 16) + b"\x01", data_size=100000))
    # A LIST/INFO chunk before the data.
    info = b"LIST" + struct.pack("<I", 16) + b"INFOINAM" + struct.pack("<I", 4) + b"demo"
    write(WAV, "list_chunk_pcm16.wav", riff(fmt(1, 1, 8000, 16), pcm(tone(40, 8000), 16), extra_chunks=info))
    sndfile_seeds()


class SF_INFO(ctypes.Structure):
    _fields_ = [("frames", ctypes.c_int64), ("samplerate", ctypes.c_int), ("channels", ctypes.c_int),
                ("format", ctypes.c_int), ("sections", ctypes.c_int), ("seekable", ctypes.c_int)]


def sndfile_seeds():
    name = ctypes.util.find_library("sndfile")
    if not name:
        print("libsndfile not found: only the hand-built WAV seeds were written")
        return
    sf = ctypes.CDLL(name)
    sf.sf_open.restype = ctypes.c_void_p
    sf.sf_open.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.POINTER(SF_INFO)]
    sf.sf_writef_float.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_float), ctypes.c_int64]
    sf.sf_close.argtypes = [ctypes.c_void_p]
    SFM_WRITE = 0x20
    formats = [  # file name, major | subtype, rate, channels, frames
        ("ulaw_8k.wav", 0x010000 | 0x0010, 8000, 1, 120),
        ("alaw_8k.wav", 0x010000 | 0x0011, 8000, 1, 120),
        ("ima_adpcm_16k.wav", 0x010000 | 0x0012, 16000, 1, 505),
        ("ms_adpcm_16k.wav", 0x010000 | 0x0013, 16000, 1, 500),
        ("pcm16_stereo.aiff", 0x020000 | 0x0002, 16000, 2, 80),
        ("float_mono.aiff", 0x020000 | 0x0006, 22050, 1, 60),
        ("pcm16_mono.au", 0x030000 | 0x0002, 8000, 1, 100),
        ("pcm24_mono.caf", 0x180000 | 0x0003, 16000, 1, 80),
        ("pcm16_mono.w64", 0x0B0000 | 0x0002, 16000, 1, 80),
        ("pcm16_mono.flac", 0x170000 | 0x0002, 16000, 1, 400),
        ("pcm16_stereo_rf64.wav", 0x220000 | 0x0002, 16000, 2, 60),
        ("vorbis_mono.oga", 0x200000 | 0x0060, 16000, 1, 800),
    ]
    for file_name, format_code, rate, channels, frames in formats:
        path = os.path.join(WAV, file_name)
        info = SF_INFO(0, rate, channels, format_code, 0, 0)
        handle = sf.sf_open(path.encode(), SFM_WRITE, ctypes.byref(info))
        if not handle:
            print("libsndfile cannot write %s: skipped" % file_name)
            continue
        values = [v for x in tone(frames, rate) for v in [x] * channels]
        buffer = (ctypes.c_float * len(values))(*values)
        sf.sf_writef_float(handle, buffer, frames)
        sf.sf_close(handle)
        if os.path.getsize(path) > 16384:
            os.remove(path)
            print("%s is larger than the wav harness's max_len: removed" % file_name)


# --- containers ------------------------------------------------------------------------------------------
def read_sections(path):
    data = open(path, "rb").read()
    magic, version = data[:8], struct.unpack("<I", data[8:12])[0]
    pos, end, sections = 12, len(data) - 4, []
    while pos < end:
        (n,) = struct.unpack("<Q", data[pos:pos + 8])
        sections.append(data[pos + 8:pos + 8 + n])
        pos += 8 + n
    return magic, version, sections


def container(magic, version, sections):
    body = magic + struct.pack("<I", version)
    for s in sections:
        body += struct.pack("<Q", len(s)) + s
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


def model_seeds():
    compat = os.path.join(ROOT, "tests/data/compat")
    stub = b"state"
    m = os.path.join(compat, "demo.model")
    if os.path.exists(m):
        magic, version, s = read_sections(m)
        header, skeleton, mean, std = s[0], s[1], s[2], s[3]
        write(MODEL, "demo_small.model", container(magic, version, [header, skeleton, mean, std, stub, b""]))
        write(MODEL, "demo_small_v1.model", container(magic, 1, [header, skeleton, mean, std, stub]))
        # (A model with feature_size 0 and empty statistics is not a seed: read_model_file passes the
        # empty vectors' null data() to memcpy, tests/corpus/fuzz-crashes/model-zero-features-memcpy-null.)
        h = json.loads(header)
        h["trained_steps"] = 0
        h["joints"] = h["joints"][:1]
        write(MODEL, "one_feature_ckpt.model",
              container(magic, version, [json.dumps(h).replace('"feature_size": 90', '"feature_size": 1').encode(),
                                         b"", mean[:4], std[:4], b"", b"ckpt"]))
    p = os.path.join(compat, "demo.prior")
    if os.path.exists(p):
        magic, version, s = read_sections(p)
        write(MODEL, "demo_small.prior", container(magic, version, [s[0], s[1], stub, b""]))
    f = os.path.join(compat, "demo.fgd")
    if os.path.exists(f):
        magic, version, s = read_sections(f)
        write(MODEL, "demo_small.fgd", container(magic, version, [s[0], stub]))


if __name__ == "__main__":
    wav_seeds()
    model_seeds()
    for folder in (WAV, MODEL):
        for name in sorted(os.listdir(folder)):
            print("%6d %s" % (os.path.getsize(os.path.join(folder, name)), os.path.join(folder, name)))
