#!/usr/bin/env python3
"""The PyTorch reference of bvhtok's built-in vqvae codec, for bench_codec's ratios.

The same model as codec/src/networks.cpp and quantizers.cpp (T2M-GPT topology, EMA vector quantizer
with dead-code reset), the same loss (L1 / variance + 0.5 velocity L1 + commitment), the same AdamW
step, written the way a PyTorch user would write it. Prints one JSON object:
  {"train_steps_per_s": ..., "encode_windows_per_s": ..., "decode_windows_per_s": ..., "threads": N}
Usage: codec_reference.py --width 256 --features 108 --codebook 128 --batch 32 --threads 2
"""
import argparse
import json
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


class ResidualBlock(nn.Module):
    def __init__(self, width, dilation):
        super().__init__()
        self.dilated = nn.Conv1d(width, width, 3, 1, dilation, dilation)
        self.mix = nn.Conv1d(width, width, 1)

    def forward(self, x):
        return x + self.mix(F.relu(self.dilated(F.relu(x))))


def residual_stack(width, depth, growth):
    return [ResidualBlock(width, growth ** i) for i in reversed(range(depth))]


def encoder(p, width, code_dim, steps=2, depth=3, growth=3):
    layers = [nn.Conv1d(p, width, 3, 1, 1), nn.ReLU()]
    for _ in range(steps):
        layers += [nn.Conv1d(width, width, 4, 2, 1)] + residual_stack(width, depth, growth)
    layers.append(nn.Conv1d(width, code_dim, 3, 1, 1))
    return nn.Sequential(*layers)


def decoder(p, width, code_dim, steps=2, depth=3, growth=3):
    layers = [nn.Conv1d(code_dim, width, 3, 1, 1), nn.ReLU()]
    for _ in range(steps):
        layers += residual_stack(width, depth, growth) + [nn.Upsample(scale_factor=2, mode="nearest"),
                                                          nn.Conv1d(width, width, 3, 1, 1)]
    layers += [nn.Conv1d(width, width, 3, 1, 1), nn.ReLU(), nn.Conv1d(width, p, 3, 1, 1)]
    return nn.Sequential(*layers)


class EmaQuantizer(nn.Module):
    def __init__(self, codes, dim, decay=0.99, eps=1e-5, dead_fraction=0.1):
        super().__init__()
        self.decay, self.eps, self.dead_fraction = decay, eps, dead_fraction
        self.register_buffer("codebook", torch.randn(codes, dim))
        self.register_buffer("ema_count", torch.ones(codes))
        self.register_buffer("ema_sum", self.codebook.clone())
        self.initialised = False

    def nearest(self, flat):
        distance = self.codebook.pow(2).sum(1)[None, :] - 2 * flat @ self.codebook.t()
        return distance.argmin(1)

    def forward(self, z):
        n, d, length = z.shape
        flat = z.permute(0, 2, 1).reshape(-1, d)
        k = self.codebook.shape[0]
        with torch.no_grad():
            x = flat.detach()
            expected = x.shape[0] / k
            if self.training and not self.initialised:
                self.codebook.copy_(x[torch.randint(0, x.shape[0], (k,))])
                self.ema_count.fill_(expected)
                self.ema_sum.copy_(self.codebook * expected)
                self.initialised = True
            codes = self.nearest(x)
            if self.training:
                counts = torch.bincount(codes, minlength=k).float()
                sums = torch.zeros_like(self.ema_sum).index_add_(0, codes, x)
                self.ema_count.mul_(self.decay).add_(counts, alpha=1 - self.decay)
                self.ema_sum.mul_(self.decay).add_(sums, alpha=1 - self.decay)
                total = self.ema_count.sum()
                smoothed = (self.ema_count + self.eps) / (total + k * self.eps) * total
                self.codebook.copy_(self.ema_sum / smoothed[:, None])
                dead = (self.ema_count < self.dead_fraction * expected).nonzero().squeeze(1)
                if dead.numel():
                    replacement = x[torch.randint(0, x.shape[0], (dead.numel(),))]
                    self.codebook.index_copy_(0, dead, replacement)
                    self.ema_sum.index_copy_(0, dead, replacement * expected)
                    self.ema_count.index_fill_(0, dead, expected)
        chosen = self.codebook.index_select(0, codes)
        commitment = F.mse_loss(flat, chosen.detach())
        quantized = (flat + (chosen - flat).detach()).reshape(n, length, d).permute(0, 2, 1)
        return quantized, codes.reshape(n, length), commitment

    def dequantize(self, codes):
        return self.codebook.index_select(0, codes.reshape(-1)).reshape(codes.shape[0], codes.shape[1], -1).permute(0, 2, 1)


class Tokenizer(nn.Module):
    def __init__(self, p, width, code_dim, codes):
        super().__init__()
        self.encoder = encoder(p, width, code_dim)
        self.quantizer = EmaQuantizer(codes, code_dim)
        self.decoder = decoder(p, width, code_dim)


def main():
    a = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    a.add_argument("--width", type=int, default=256)
    a.add_argument("--code-dim", type=int, default=128)
    a.add_argument("--features", type=int, default=108)
    a.add_argument("--codebook", type=int, default=128)
    a.add_argument("--frames", type=int, default=64)
    a.add_argument("--batch", type=int, default=32)
    a.add_argument("--windows", type=int, default=1024, help="windows for the encode/decode timing")
    a.add_argument("--steps", type=int, default=10, help="timed training steps (after --warmup untimed)")
    a.add_argument("--warmup", type=int, default=2, help="untimed training steps first")
    a.add_argument("--threads", type=int, default=1)
    a.add_argument("--repeats", type=int, default=7, help="timed encode/decode runs (the fastest counts)")
    a.add_argument("--seconds", type=float, default=10.0, help="at most this long per timing")
    o = a.parse_args()
    torch.set_num_threads(o.threads)
    torch.manual_seed(0)
    model = Tokenizer(o.features, o.width, o.code_dim, o.codebook)
    optimizer = torch.optim.AdamW(model.parameters(), lr=2e-4, betas=(0.9, 0.99), weight_decay=0.0)
    data = torch.randn(512, o.frames, o.features)
    variance = data.var().item()

    def step():
        x = data[torch.randint(0, data.shape[0], (o.batch,))].permute(0, 2, 1).contiguous()
        quantized, _, commitment = model.quantizer(model.encoder(x))
        reconstruction = model.decoder(quantized)
        loss = (reconstruction - x).abs().mean() / variance + 0.02 * commitment
        loss = loss + 0.5 * (reconstruction.diff(dim=2) - x.diff(dim=2)).abs().mean() / variance
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    model.train()
    for _ in range(o.warmup):
        step()
    start, done = time.perf_counter(), 0
    while done < o.steps and (done < 3 or time.perf_counter() - start < o.seconds):
        step()
        done += 1
    train_rate = done / (time.perf_counter() - start)

    model.eval()
    windows = torch.randn(o.windows, o.frames, o.features)
    chunk = 256

    def encode():
        with torch.no_grad():
            return torch.cat([model.quantizer.nearest(model.encoder(windows[i:i + chunk].permute(0, 2, 1))
                                                      .permute(0, 2, 1).reshape(-1, o.code_dim))
                              .reshape(-1, o.frames // 4) for i in range(0, o.windows, chunk)])

    def decode(codes):
        with torch.no_grad():
            return torch.cat([model.decoder(model.quantizer.dequantize(codes[i:i + chunk])).permute(0, 2, 1)
                              for i in range(0, o.windows, chunk)])

    def best_rate(run):  # windows/s of the fastest of o.repeats runs after a warm-up
        run()
        best = float("inf")
        for _ in range(o.repeats):
            start = time.perf_counter()
            run()
            best = min(best, time.perf_counter() - start)
        return o.windows / best

    codes = encode()
    encode_rate = best_rate(encode)
    decode_rate = best_rate(lambda: decode(codes))
    print(json.dumps({"train_steps_per_s": train_rate, "encode_windows_per_s": encode_rate,
                      "decode_windows_per_s": decode_rate, "threads": torch.get_num_threads(),
                      "torch": torch.__version__}))


if __name__ == "__main__":
    main()
