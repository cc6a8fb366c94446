#!/usr/bin/env python3
"""The PyTorch reference of bvhtok's built-in GPT prior (`gpt`), for bench_prior's training ratio.

The same model as prior/src/networks.cpp with the defaults of prior/include/bvhtok/prior/prior_config.hpp
(Trimodal-style audio and text encoders pooled into a 16-vector condition prefix, a pre-LayerNorm GPT-2
decoder over codec tokens) and the same training step as TorchPrior::train_step (prior/src/torch_prior.cpp):
a batch of random windows, inputs [BOS, t0 .. t(K-2)] with 10 % of the non-BOS inputs replaced by random
codes, next-token cross-entropy, AdamW (lr 3e-4, betas (0.9, 0.95), weight decay 0.01), gradient norm
clipped to 1. Written the way a PyTorch user would write it. Prints one JSON object:
  {"train_steps_per_s": ..., "seconds_per_step": ..., "cpu_seconds_per_step": ..., "minor_faults_per_step": ...,
   "steps": N, "threads": N, "torch": "..."}
Usage: prior_reference.py --threads 2 --steps 20 [--batch 32 --codebook 128 --vocabulary 1000]
"""
import argparse
import json
import math
import resource
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


class AudioEncoder(nn.Module):
    """Raw waveform (N, S) -> (N, T, 32): strided Conv1d(k15, padding 7) + LeakyReLU(0.3) per layer."""

    def __init__(self, channels=(16, 32, 64, 32), strides=(5, 5, 4, 8), kernel=15, slope=0.3):
        super().__init__()
        layers, c_in = [], 1
        for c, s in zip(channels, strides):
            layers += [nn.Conv1d(c_in, c, kernel, stride=s, padding=kernel // 2), nn.LeakyReLU(slope)]
            c_in = c
        self.layers = nn.Sequential(*layers)

    def forward(self, audio):
        return self.layers(audio.unsqueeze(1)).transpose(1, 2)


class TextEncoder(nn.Module):
    """Word ids (N, T) -> (N, T, 32): embedding, dilated Conv1d(k2) + ReLU with centred padding, Linear."""

    def __init__(self, word_ids, embedding_dim=64, channels=64, kernel=2, dilations=(1, 2, 4, 8), output_dim=32):
        super().__init__()
        self.embedding = nn.Embedding(word_ids, embedding_dim, padding_idx=0)
        self.dilations = dilations
        self.convolutions = nn.ModuleList()
        c_in = embedding_dim
        for d in dilations:
            self.convolutions.append(nn.Conv1d(c_in, channels, kernel, dilation=d))
            c_in = channels
        self.output = nn.Linear(c_in, output_dim)

    def forward(self, word_ids):
        x = self.embedding(word_ids).transpose(1, 2)
        for conv, d in zip(self.convolutions, self.dilations):
            reach = (conv.kernel_size[0] - 1) * d
            x = torch.relu(conv(F.pad(x, (reach // 2, reach - reach // 2))))
        return self.output(x.transpose(1, 2))


class ConditionEncoder(nn.Module):
    def __init__(self, word_ids, width=256, frames_per_condition=4):
        super().__init__()
        self.audio = AudioEncoder()
        self.text = TextEncoder(word_ids)
        self.frames_per_condition = frames_per_condition
        self.pool = nn.Linear((32 + 32) * frames_per_condition, width)

    def forward(self, waveform, word_ids):
        frames = torch.cat([self.audio(waveform), self.text(word_ids)], 2)
        n, t = frames.shape[0], frames.shape[1]
        return self.pool(frames.reshape(n, t // self.frames_per_condition, -1))


class SelfAttention(nn.Module):
    def __init__(self, width, heads, dropout):
        super().__init__()
        self.heads = heads
        self.qkv = nn.Linear(width, 3 * width)
        self.projection = nn.Linear(width, width)
        self.attention_dropout = nn.Dropout(dropout)
        self.output_dropout = nn.Dropout(dropout)

    def forward(self, x, mask):
        n, length, width = x.shape
        head = width // self.heads
        q, k, v = self.qkv(x).view(n, length, 3, self.heads, head).permute(2, 0, 3, 1, 4)
        scores = torch.matmul(q, k.transpose(-2, -1)) * (1.0 / math.sqrt(head)) + mask
        weights = self.attention_dropout(torch.softmax(scores, -1))
        y = torch.matmul(weights, v).transpose(1, 2).reshape(n, length, width)
        return self.output_dropout(self.projection(y))


class Block(nn.Module):
    def __init__(self, width, heads, mlp_ratio, dropout):
        super().__init__()
        self.attention_norm = nn.LayerNorm(width)
        self.attention = SelfAttention(width, heads, dropout)
        self.mlp_norm = nn.LayerNorm(width)
        self.expand = nn.Linear(width, mlp_ratio * width)
        self.contract = nn.Linear(mlp_ratio * width, width)
        self.dropout = nn.Dropout(dropout)

    def forward(self, x, mask):
        h = x + self.attention(self.attention_norm(x), mask)
        return h + self.dropout(self.contract(F.gelu(self.expand(self.mlp_norm(h)))))


class Gpt(nn.Module):
    def __init__(self, condition_length, tokens, codebook, width=256, layers=4, heads=8, mlp_ratio=4, dropout=0.1):
        super().__init__()
        self.condition_length = condition_length
        self.token_embedding = nn.Embedding(codebook + 1, width)
        self.position_embedding = nn.Embedding(condition_length + tokens, width)
        self.dropout = nn.Dropout(dropout)
        self.blocks = nn.ModuleList([Block(width, heads, mlp_ratio, dropout) for _ in range(layers)])
        self.final_norm = nn.LayerNorm(width)
        self.head = nn.Linear(width, codebook, bias=False)
        with torch.no_grad():  # GPT-2's initialisation: N(0, 0.02) weights, zero biases (norms untouched)
            for name, p in self.named_parameters():
                if "norm" in name:
                    continue
                if "bias" in name:
                    p.zero_()
                else:
                    p.normal_(0.0, 0.02)

    def mask(self, length):
        # Position i may attend j when j is in the prefix or j <= i.
        i, j = torch.arange(length).unsqueeze(1), torch.arange(length).unsqueeze(0)
        allowed = (j < self.condition_length).logical_or(j <= i)
        return torch.zeros(length, length).masked_fill(allowed.logical_not(), float("-inf"))

    def forward(self, condition, inputs):
        length = self.condition_length + inputs.shape[1]
        x = torch.cat([condition, self.token_embedding(inputs)], 1) + self.position_embedding.weight[:length]
        x = self.dropout(x)
        mask = self.mask(length)
        for block in self.blocks:
            x = block(x, mask)
        return self.head(self.final_norm(x[:, self.condition_length:length]))


class GptPrior(nn.Module):
    def __init__(self, vocabulary, frames, tokens, codebook, frames_per_condition=4):
        super().__init__()
        self.condition = ConditionEncoder(vocabulary + 2, frames_per_condition=frames_per_condition)
        self.gpt = Gpt(frames // frames_per_condition, tokens, codebook)


def main():
    a = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    a.add_argument("--batch", type=int, default=32)
    a.add_argument("--frames", type=int, default=64)
    a.add_argument("--tokens", type=int, default=16)
    a.add_argument("--codebook", type=int, default=128)
    a.add_argument("--samples", type=int, default=51200, help="audio samples per window")
    a.add_argument("--vocabulary", type=int, default=1000)
    a.add_argument("--windows", type=int, default=256, help="random training windows to draw batches from")
    a.add_argument("--steps", type=int, default=20, help="timed training steps (after 2 untimed)")
    a.add_argument("--threads", type=int, default=1)
    a.add_argument("--corruption", type=float, default=0.1)
    o = a.parse_args()
    torch.set_num_threads(o.threads)
    torch.manual_seed(0)
    model = GptPrior(o.vocabulary, o.frames, o.tokens, o.codebook)
    optimizer = torch.optim.AdamW(model.parameters(), lr=3e-4, betas=(0.9, 0.95), weight_decay=0.01)
    # Random windows, stored as a dataset stores them: float audio, int32 word ids and tokens.
    audio = torch.rand(o.windows, o.samples) * 2 - 1
    word_ids = torch.randint(0, o.vocabulary + 2, (o.windows, o.frames), dtype=torch.int32)
    tokens = torch.randint(0, o.codebook, (o.windows, o.tokens), dtype=torch.int32)
    bos = o.codebook

    def step():
        index = torch.randint(0, o.windows, (o.batch,))
        a_b, w_b, t_b = audio.index_select(0, index), word_ids.index_select(0, index).long(), tokens.index_select(0, index).long()
        inputs = torch.cat([torch.full((o.batch, 1), bos, dtype=torch.long), t_b[:, :-1]], 1)
        corrupt = torch.rand(inputs.shape) < o.corruption
        corrupt[:, 0] = False  # never BOS
        inputs = torch.where(corrupt, torch.randint(0, o.codebook, inputs.shape), inputs)
        logits = model.gpt(model.condition(a_b, w_b), inputs)
        loss = F.cross_entropy(logits.reshape(-1, o.codebook), t_b.reshape(-1))
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        optimizer.step()
        return loss.item()

    model.train()
    for _ in range(2):
        step()
    before = resource.getrusage(resource.RUSAGE_SELF)
    start = time.perf_counter()
    for _ in range(o.steps):
        step()
    seconds = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_SELF)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    print(json.dumps({"train_steps_per_s": o.steps / seconds, "seconds_per_step": seconds / o.steps,
                      "cpu_seconds_per_step": cpu / o.steps, "minor_faults_per_step": (after.ru_minflt - before.ru_minflt) / o.steps,
                      "steps": o.steps, "threads": torch.get_num_threads(), "torch": torch.__version__}))


if __name__ == "__main__":
    main()
