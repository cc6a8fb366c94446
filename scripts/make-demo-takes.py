#!/usr/bin/env python3
"""Makes the demo takes in data/takes/ (run once; the output is committed).

Each take is a real motion clip (data/takes/SPLIT/bvh/NAME.bvh, MIT, see data/ATTRIBUTION.md; kept as
committed) paired with speech
synthesised by espeak-ng word by word, so every word's start and end time is known exactly. The
speech has a long pause in the middle, so a dataset build drops the windows that fall inside it.
Needs: espeak-ng (Debian package), python3 (standard library only).
Usage: python3 scripts/make-demo-takes.py
"""
import os, shutil, subprocess, tempfile, wave

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
TAKES = [
    # name, split, speaker, [(pause before in s, sentence), ...]
    ("demo_000", "trn", "1",
     [(0.3, "talking with your hands"), (4.6, "is what everybody does")]),
    ("demo_001", "val", "2",
     [(0.5, "when I explain something I move my arms like this"), (5.0, "and then I stop and think"),
      (0.4, "before I go on")]),
]


def speak(word, directory):
    path = os.path.join(directory, "w.wav")
    subprocess.run(["espeak-ng", "-v", "en", "-s", "150", "-w", path, word], check=True)
    with wave.open(path) as w:
        rate, frames = w.getframerate(), w.readframes(w.getnframes())
    # trim the silence espeak puts around a word (16-bit mono samples below 1 % of full scale)
    samples = [int.from_bytes(frames[i:i + 2], "little", signed=True) for i in range(0, len(frames), 2)]
    loud = [i for i, s in enumerate(samples) if abs(s) > 327]
    samples = samples[loud[0]:loud[-1] + 1] if loud else []
    return rate, samples


def make_take(name, split, speaker, sentences, scratch):
    rate, audio, lines = None, [], []
    for pause, sentence in sentences:
        for k, word in enumerate(sentence.split()):
            r, samples = speak(word, scratch)
            rate = rate or r
            gap = pause if k == 0 else 0.08
            audio += [0] * int(gap * rate)
            start = len(audio) / rate
            audio += samples
            lines.append("%.3f\t%.3f\t%s" % (start, len(audio) / rate, word))
    out = os.path.join(ROOT, "data", "takes", split)
    # pad with silence to the length of the motion clip (Frames x Frame Time)
    header = dict(line.split(":", 1) for line in open(os.path.join(out, "bvh", name + ".bvh"))
                  if line.startswith(("Frames:", "Frame Time:")))
    motion_seconds = int(header["Frames"]) * float(header["Frame Time"])
    audio += [0] * max(0, int(motion_seconds * rate) - len(audio))
    for sub in ("tsv", "wav"):
        os.makedirs(os.path.join(out, sub), exist_ok=True)
    with open(os.path.join(out, "tsv", name + ".tsv"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with wave.open(os.path.join(out, "wav", name + ".wav"), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(b"".join(int(s).to_bytes(2, "little", signed=True) for s in audio))
    with open(os.path.join(out, "metadata.csv"), "a") as f:
        f.write("%s,finger_incl,%s\n" % (name, speaker))
    print("%s/%s: %d words, %.2f s of speech" % (split, name, len(lines), len(audio) / rate))


if __name__ == "__main__":
    for split in ("trn", "val"):
        for sub in ("tsv", "wav"):
            shutil.rmtree(os.path.join(ROOT, "data", "takes", split, sub), ignore_errors=True)
        if os.path.exists(os.path.join(ROOT, "data", "takes", split, "metadata.csv")):
            os.remove(os.path.join(ROOT, "data", "takes", split, "metadata.csv"))
    with tempfile.TemporaryDirectory() as scratch:
        for take in TAKES:
            make_take(*take, scratch)
