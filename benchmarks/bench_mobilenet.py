"""Cost of the frozen MobileNetV2 encoder per training step, against the trainable CNN.

Prints the encoder's ms per 320 x 240 frame at batch 1, 5, 8 and 50, then ms per env step of
the ``thesis-code`` preset's pattern (one env): each step one rollout forward of one frame,
and per rollout of T = 20 steps 4 epochs x 4 minibatches of 5 frames (0.8 minibatch forwards
per step). That pattern is timed twice: recomputing every minibatch's features, and through
the extractor's memo (``MobileNetV2Features``: each frame through the network once, the
update epochs served from the memo). Then the CNN's ms per step on its 64 x 64 frames in the
same pattern (forward and backward, as it is trained), and the ratio. The weights are a
random state dict of the same architecture (the cost does not depend on the values); the
SB3 overhead around the encoders is not included.

    python benchmarks/bench_mobilenet.py [--repeats 5] [--threads 1]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch

from safeland.config import EnvConfig
from safeland.envs.landing import observation_space
from safeland.train.extractors import MobileNetV2Features, SmallCNN
from safeland.train.mobilenet import MobileNetV2, preprocess

BATCHES = (1, 5, 8, 50)
T, EPOCHS, MINIBATCH = 20, 4, 5
UPDATES_PER_STEP = EPOCHS * (T // MINIBATCH) / T  # 0.8 minibatch passes per env step


def _best_ms(fn, repeats: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * min(times)


def mobilenet_ms(repeats: int) -> dict[int, float]:
    """ms per call of preprocess + features on a batch of 320 x 240 frames, per batch size."""
    net = MobileNetV2().eval()
    out = {}
    for n in BATCHES:
        frames = torch.rand(n, 3, 240, 320)

        def call(frames=frames):
            with torch.no_grad():
                net.features(preprocess(frames))

        out[n] = _best_ms(call, repeats)
    return out


def memo_step_ms(repeats: int) -> float:
    """ms per env step of the thesis-code pattern through ``MobileNetV2Features`` and its
    memo: T rollout calls of one frame, then EPOCHS x T / MINIBATCH calls of MINIBATCH
    frames drawn from the rollout."""
    space = observation_space(EnvConfig().replace(camera__width=320, camera__height=240))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "random-mobilenet.pth"
        torch.save(MobileNetV2().state_dict(), path)
        ex = MobileNetV2Features(space, str(path), sha256_prefix=None)
    gen = torch.Generator().manual_seed(0)

    def rollout_and_update():
        ex.memo.clear()
        frames = torch.rand(T, 3, 240, 320, generator=gen)
        for i in range(T):
            ex.image_features(frames[i : i + 1])
        for _ in range(EPOCHS):
            for idx in torch.randperm(T, generator=gen).split(MINIBATCH):
                ex.image_features(frames[idx])

    return _best_ms(rollout_and_update, max(repeats // 2, 1)) / T


def cnn_ms(repeats: int) -> dict[int, float]:
    """ms per call of the CNN: forward at batch 1, forward + backward at batch 5."""
    cnn = SmallCNN(observation_space(EnvConfig()))
    obs = {n: {"image": torch.rand(n, 3, 64, 64), "altitude": torch.rand(n, 1)} for n in (1, 5)}

    def rollout():
        with torch.no_grad():
            cnn(obs[1])

    def update():
        cnn.zero_grad()
        cnn(obs[5]).sum().backward()

    return {1: _best_ms(rollout, repeats), 5: _best_ms(update, repeats)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (training: 1)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    mob = mobilenet_ms(args.repeats)
    print(f"MobileNetV2 features, 320 x 240 frames, {args.threads} torch thread(s):")
    for n, ms in mob.items():
        print(f"  batch {n:3d}: {ms:8.1f} ms per call, {ms / n:6.1f} ms per frame")
    mob_step = mob[1] + UPDATES_PER_STEP * mob[5]
    cnn = cnn_ms(args.repeats)
    cnn_step = cnn[1] + UPDATES_PER_STEP * cnn[5]
    print(f"per env step of thesis-code (1 + {UPDATES_PER_STEP:g} x batch 5):")
    memo = memo_step_ms(args.repeats)
    print(f"  MobileNetV2, recomputed:         {mob_step:8.1f} ms/step")
    print(f"  MobileNetV2, memoised:           {memo:8.1f} ms/step "
          f"({mob_step / memo:.1f} x less)")  # fmt: skip
    print(f"  CNN (trained, 64 x 64):          {cnn_step:8.2f} ms/step (x2 with separate "
          "actor and critic encoders)")  # fmt: skip
    print(f"  ratio MobileNetV2 (memoised) / CNN: {memo / cnn_step:5.1f}")
    print(f"  MobileNetV2 alone over 15,000 steps: {memo * 15_000 / 3.6e6:.2f} h per run "
          f"(recomputed: {mob_step * 15_000 / 3.6e6:.2f} h)")  # fmt: skip


if __name__ == "__main__":
    main()
