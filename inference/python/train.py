"""Trains the reference policy on a dp3-zarr export (omnidp export --to dp3-zarr): DDPM
noise-prediction loss, AdamW with warm-up and cosine decay, an EMA of the weights, checkpoints;
writes an omnidp weight file (the EMA weights) that omnidp infer / run-policy / eval read.

usage: /usr/bin/python3 train.py DATA.zarr|DATA.npz OUT_WEIGHTS.h5 [--encoder tap|maxpool]
       [--action upper|upper,loco_velocity,loco_height]
       [--prediction sample|epsilon] [--steps N]
       [--batch B] [--frames T] [--points P] [--lr LR] [--seed S] [--device cpu|cuda]
       [--checkpoint-dir DIR --checkpoint-every N] [--resume CKPT] [--config JSON]
       [--max-minutes M]

DATA.npz: the same export packed by pack.py, for a machine without zarr.

Several processes (GPUs, or CPU processes with gloo) under PyTorch's launcher, same arguments:
       /usr/bin/python3 -m torch.distributed.run --nproc_per_node N train.py DATA OUT ...
(`torchrun` is that module's script where PyTorch is installed by pip). Each process samples its
own batches (--batch per process); gradients are averaged by DistributedDataParallel; rank 0 writes.
"""
import argparse, json, math, os, sys, time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import export_data  # noqa: E402
import omnidp_policy as op  # noqa: E402


# The export's --action texts a policy can be trained on, and their widths (docs/inference.md).
ACTION_LAYOUTS = {"upper": 28, "upper,loco_velocity,loco_height": 33}
HEIGHT, HEIGHT_SET = 31, 32  # columns of loco_height in the wider layout


def parse():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", help="dp3-zarr export (--state qpos, and --action as below), or that "
                                 "export packed by pack.py (.npz: no zarr needed)")
    ap.add_argument("out", help="weight file to write (HDF5, docs/inference.md)")
    ap.add_argument("--action", choices=list(ACTION_LAYOUTS), default="upper",
                    help="the export's --action: upper (28 joint targets), or "
                         "upper,loco_velocity,loco_height (33: also vx, vy, dyaw, the height and its "
                         "flag; a policy that walks and crouches, e.g. for pour-ov)")
    ap.add_argument("--encoder", choices=["tap", "maxpool"], default="tap",
                    help="tap: Time-Aware Attention Pooling over --frames frames; maxpool: max pooling "
                         "over a single frame (the ablation baseline)")
    ap.add_argument("--prediction", choices=["sample", "epsilon"], default="sample",
                    help="what the network predicts: the clean chunk (sample) or the noise (epsilon). "
                         "On a short (CPU) budget epsilon's samples stay noise: docs/inference.md")
    ap.add_argument("--steps", type=int, default=20, help="optimiser steps")
    ap.add_argument("--batch", type=int, default=8, help="samples per step (per process)")
    ap.add_argument("--frames", type=int, default=None, help="observation frames T (default 3; maxpool 1)")
    ap.add_argument("--points", type=int, default=1024, help="points per frame (the first P of each)")
    ap.add_argument("--lr", type=float, default=1e-4, help="peak learning rate")
    ap.add_argument("--warmup", type=int, default=None, help="warm-up steps (default 5%% of --steps)")
    ap.add_argument("--ema", type=float, default=0.999,
                    help="EMA decay of the written weights (0: the raw weights)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--device", choices=["cpu", "cuda"], default="cpu")
    ap.add_argument("--threads", type=int, default=0, help="CPU threads per process (0: PyTorch's default)")
    ap.add_argument("--checkpoint-dir", default=None, help="where checkpoints go (model, EMA, optimiser)")
    ap.add_argument("--checkpoint-every", type=int, default=0, help="steps between checkpoints (0: none)")
    ap.add_argument("--resume", default=None, help="checkpoint to continue from")
    ap.add_argument("--log-every", type=int, default=1, help="steps between loss lines")
    ap.add_argument("--max-minutes", type=float, default=0,
                    help="a time budget (0: none): after the first 60 steps the learning-rate "
                         "schedule is shortened to the steps that fit in it (said when it is), and "
                         "training stops when it is spent, writing the weights then")
    ap.add_argument("--config", default="{}",
                    help='network overrides as JSON, e.g. \'{"down_dims": [64, 128, 256]}\' (keys: '
                         "omnidp_policy.DEFAULT_CONFIG)")
    return ap.parse_args()


def fail(msg):
    sys.exit(f"train.py: {msg}")


def load_data(path):
    """export_data.read, its errors one line: (point_cloud, state, action, episode_ends)."""
    try:
        return export_data.read(path)
    except export_data.ExportError as e:
        fail(e)


class Denoiser(torch.nn.Module):
    """The training forward as one module, so that DistributedDataParallel sees one call."""

    def __init__(self, policy):
        super().__init__()
        self.policy = policy

    def forward(self, xt, t, pts, st):
        return self.policy.unet(xt, t, self.policy.global_cond(pts, st))


def main():
    a = parse()
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    if a.device == "cuda" and not torch.cuda.is_available():
        fail("--device cuda, but this PyTorch sees no CUDA device")
    if world > 1:
        import torch.distributed as dist
        dist.init_process_group("nccl" if a.device == "cuda" else "gloo")
    device = torch.device(f"cuda:{local_rank}" if a.device == "cuda" else "cpu")
    if a.threads > 0:
        torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)  # the same initial weights on every rank
    rng = np.random.default_rng([a.seed, rank])  # each rank its own batches
    frames = a.frames if a.frames is not None else (1 if a.encoder == "maxpool" else 3)
    try:
        overrides = json.loads(a.config)
    except json.JSONDecodeError as e:
        fail(f"--config is not JSON: {e}")
    unknown = set(overrides) - set(op.DEFAULT_CONFIG)
    if unknown:
        fail(f"--config: unknown keys {sorted(unknown)}")

    t0 = time.monotonic()
    pc, state, action, ends = load_data(a.data)
    if state.shape[1] != 43 or action.shape[1] != ACTION_LAYOUTS[a.action]:
        fail(f"{a.data}: expects an export with --state qpos (43) and --action {a.action} "
             f"({ACTION_LAYOUTS[a.action]}), got {state.shape[1]} / {action.shape[1]} columns")
    if a.action != "upper":
        # Where no height is commanded (flag 0) the column holds a 0 that stands for "missing":
        # the network is taught the middle of the commanded heights there instead, so that the
        # 0 does not stretch the height's scale; the runner reads the flag and ignores it.
        action = action.astype(np.float64)
        flag = action[:, HEIGHT_SET] > 0.5
        if flag.any():
            h = action[flag, HEIGHT]
            action[~flag, HEIGHT] = (h.min() + h.max()) / 2
        if rank == 0:
            print(f"loco: a height commanded in {flag.mean() * 100:.0f} % of the frames", flush=True)
    if pc.shape[1] < a.points:
        fail(f"{a.data}: the export has {pc.shape[1]} points per frame, fewer than --points {a.points}")
    pc = pc[:, : a.points]  # in memory: one chunk decode per frame, once
    pc = export_data.metres(pc)  # pack.py's whole millimetres: the export's float32 values again
    if rank == 0:
        print(f"data: {len(ends)} episodes, {len(state)} frames, {a.points} points per frame "
              f"({pc.nbytes / 2**20:.0f} MiB, read in {time.monotonic() - t0:.1f} s); "
              f"{world} process{'es' if world > 1 else ''} on {a.device}", flush=True)
    starts = np.concatenate([[0], ends[:-1]])
    episode_of = np.repeat(np.arange(len(ends)), np.diff(np.concatenate([[0], ends])))

    if "prediction_type" in overrides and overrides["prediction_type"] != a.prediction:
        fail(f"--config prediction_type {overrides['prediction_type']!r} contradicts --prediction {a.prediction}")
    for key, value in (("action_dim", ACTION_LAYOUTS[a.action]), ("action_layout", a.action)):
        if key in overrides and overrides[key] != value:
            fail(f"--config {key} {overrides[key]!r} contradicts --action {a.action}")
    policy = op.Policy(dict(overrides, frames=frames, points=a.points, encoder=a.encoder,
                            prediction_type=a.prediction, action_dim=ACTION_LAYOUTS[a.action],
                            action_layout=a.action))
    c = policy.c
    lo, hi = action.min(axis=0), action.max(axis=0)
    span = np.maximum(hi - lo, 1e-3)
    lo, hi = lo - 0.05 * span, hi + 0.05 * span  # margin: targets near the data's edge stay inside [-1, 1]
    policy.action_min.copy_(torch.from_numpy(lo.astype(np.float32)))
    policy.action_max.copy_(torch.from_numpy(hi.astype(np.float32)))
    policy.to(device)
    ema = op.Policy(c).to(device)
    ema.load_state_dict(policy.state_dict())
    for p in ema.parameters():
        p.requires_grad_(False)
    model = Denoiser(policy)
    if world > 1:
        model = torch.nn.parallel.DistributedDataParallel(
            model, device_ids=[local_rank] if a.device == "cuda" else None)
    ac = torch.tensor(op.ddim_alphas_cumprod(c["train_timesteps"]), dtype=torch.float32, device=device)
    opt = torch.optim.AdamW(policy.parameters(), lr=a.lr, weight_decay=1e-6)
    total = [a.steps]  # the schedule's length in steps: --max-minutes may shorten it, once

    def lr_factor(s):
        warmup = a.warmup if a.warmup is not None else max(1, total[0] // 20)
        return min(1.0, (s + 1) / warmup) * 0.5 * (1 + math.cos(math.pi * min(1.0, s / max(1, total[0]))))

    sched = torch.optim.lr_scheduler.LambdaLR(opt, lr_factor)
    first = 0
    if a.resume:
        ck = torch.load(a.resume, map_location=device)
        if ck["config"] != c:
            fail(f"{a.resume}: checkpoint config differs from this run's ({ck['config']} vs {c})")
        policy.load_state_dict(ck["model"])
        ema.load_state_dict(ck["ema"])
        opt.load_state_dict(ck["optimizer"])
        sched.load_state_dict(ck["scheduler"])
        first = ck["step"]
        if ck.get("shortened_to"):  # the schedule --max-minutes fitted, not --steps'
            total[0] = ck["shortened_to"]
        if rank == 0:
            print(f"resumed from {a.resume} at step {first}"
                  + (f" of the {total[0]} steps --max-minutes fitted" if ck.get("shortened_to") else ""),
                  flush=True)
    if a.checkpoint_every > 0 and not a.checkpoint_dir:
        fail("--checkpoint-every needs --checkpoint-dir")
    if a.checkpoint_dir and rank == 0:
        os.makedirs(a.checkpoint_dir, exist_ok=True)

    def save_checkpoint(done):
        path = os.path.join(a.checkpoint_dir, f"step_{done:07d}.pt")
        torch.save({"step": done, "config": c, "model": policy.state_dict(), "ema": ema.state_dict(),
                    "optimizer": opt.state_dict(), "scheduler": sched.state_dict(),
                    "shortened_to": total[0] if total[0] != a.steps else None}, path + ".tmp")
        os.replace(path + ".tmp", path)  # a crash never leaves half a checkpoint
        print(f"checkpoint {path}", flush=True)

    n = len(episode_of)
    H, T = c["horizon"], c["frames"]
    # The whole data set on the training device (a GPU: no copy per step), in the dtypes the
    # network takes; each batch is indexed out of it.
    ema_params = list(ema.parameters())
    model_params = [p.detach() for p in policy.parameters()]
    pc_d = torch.from_numpy(np.ascontiguousarray(pc, dtype=np.float32)).to(device)
    state_d = torch.from_numpy(state.astype(np.float32)).to(device)
    action_d = torch.from_numpy(((action - lo) / (hi - lo) * 2 - 1).astype(np.float32)).to(device)
    t_start = time.monotonic()
    # --max-minutes: the rate is measured over `probe` steps after `settle` (the first steps on a
    # GPU also tune its kernels), then the schedule is shortened to the steps that fit, with a
    # 5 % margin; a hard stop stays behind it.
    settle, probe, t_settled = 10, 50, None
    nonfinite_at = torch.tensor(0, device=device)  # the first step with a non-finite loss; 0: none
    step = first
    stopped = False
    while step < total[0]:
        if a.max_minutes > 0:
            now = time.monotonic()
            if step == first + settle:
                t_settled = now
            if step == first + settle + probe:
                left = a.max_minutes * 60 - (now - t_start)
                fit = torch.tensor(float(step + int(probe / (now - t_settled) * left * 0.95)), device=device)
                if world > 1:  # every rank takes rank 0's
                    torch.distributed.broadcast(fit, src=0)
                fit = max(step + 1, int(fit.item()))
                if fit < total[0]:
                    total[0] = fit
                    if rank == 0:
                        print(f"--max-minutes {a.max_minutes:g}: {fit} steps fit "
                              f"({probe / (now - t_settled):.2f} steps/s), not {a.steps}: "
                              f"the learning-rate schedule is fitted to {fit} steps", flush=True)
            over = now - t_start > a.max_minutes * 60
            if world > 1:  # every rank stops at the same step, or the next all-reduce waits forever
                flag = torch.tensor([1.0 if over else 0.0], device=device)
                torch.distributed.all_reduce(flag, op=torch.distributed.ReduceOp.MAX)
                over = flag.item() > 0
            if over:
                stopped = True
                break
        idx = rng.integers(0, n, a.batch)
        e = episode_of[idx]
        s, end = starts[e], ends[e]
        window = np.maximum(s[:, None], idx[:, None] - (T - 1) + np.arange(T)[None, :])  # oldest first, padded
        rows = np.minimum(end[:, None] - 1, idx[:, None] + np.arange(H)[None, :])
        pts = pc_d[torch.from_numpy(window).to(device)]
        st = state_d[torch.from_numpy(idx).to(device)]
        x0 = action_d[torch.from_numpy(rows).to(device)]
        t = torch.randint(0, c["train_timesteps"], (a.batch,), device=device)
        eps = torch.randn_like(x0)
        abar = ac[t].view(-1, 1, 1)
        xt = abar.sqrt() * x0 + (1 - abar).sqrt() * eps
        pred = model(xt, t, pts, st)
        target = eps if c["prediction_type"] == "epsilon" else x0
        loss = torch.nn.functional.mse_loss(pred, target)
        # Noted on the device, read at each loss line (a check every step would make the host
        # wait for a GPU every step).
        nonfinite_at = torch.where((nonfinite_at == 0) & ~torch.isfinite(loss), step + 1, nonfinite_at)
        last_line = (step + 1) % a.log_every == 0 or step + 1 == total[0]
        if last_line and nonfinite_at.item() != 0:
            fail(f"loss is not finite at step {nonfinite_at.item()}")
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        with torch.no_grad():
            d = min(a.ema, (1 + step) / (10 + step))  # the usual warm-up of the decay
            # One kernel per operation for all tensors (on a GPU, a launch per tensor costs more
            # than this small network's arithmetic).
            torch._foreach_mul_(ema_params, d)
            torch._foreach_add_(ema_params, model_params, alpha=1 - d)
            for be, bm in zip(ema.buffers(), policy.buffers()):
                be.copy_(bm)
        if rank == 0 and last_line:
            el = time.monotonic() - t_start
            rate = (step + 1 - first) / max(el, 1e-9)
            print(f"step {step + 1}/{total[0]}  loss {loss.item():.4f}  lr {sched.get_last_lr()[0]:.2e}  "
                  f"{rate:.2f} steps/s  eta {(total[0] - step - 1) / max(rate, 1e-9) / 60:.1f} min", flush=True)
        if rank == 0 and a.checkpoint_every > 0 and (step + 1) % a.checkpoint_every == 0:
            save_checkpoint(step + 1)
        step += 1
    if nonfinite_at.item() != 0:
        fail(f"loss is not finite at step {nonfinite_at.item()}")
    last = step  # steps taken
    if stopped and rank == 0:
        print(f"stopped by --max-minutes {a.max_minutes:g} after step {last} of {total[0]} "
              f"(the learning rate at {sched.get_last_lr()[0]:.2e}, not yet decayed to 0)", flush=True)
        if a.checkpoint_dir and last > first:  # --resume continues the same schedule from here
            save_checkpoint(last)
    if world > 1:  # DistributedDataParallel keeps the replicas equal: check it before writing one
        sums = torch.stack([p.detach().double().sum() for p in policy.parameters()])
        spread = sums.clone()
        torch.distributed.all_reduce(spread, op=torch.distributed.ReduceOp.MAX)
        low = sums.clone()
        torch.distributed.all_reduce(low, op=torch.distributed.ReduceOp.MIN)
        if not torch.allclose(spread, low, rtol=0, atol=1e-9):
            fail(f"rank {rank}: the replicas' weights differ after training")
        if rank == 0:
            print(f"replicas equal on all {world} processes", flush=True)
    if rank == 0:
        written = ema if a.ema > 0 else policy
        op.save_weights(written.cpu(), a.out)
        print(f"wrote {a.out} ({a.encoder}, {c['frames']} frames x {a.points} points, "
              f"{c['prediction_type']} prediction, {'EMA' if a.ema > 0 else 'raw'} weights, "
              f"{last} steps)")
    if world > 1:
        torch.distributed.destroy_process_group()


if __name__ == "__main__":
    main()
