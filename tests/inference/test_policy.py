"""The C++ policy against the PyTorch reference: same random weights, inputs and noise; outputs
must agree to 1e-4 (relative to their scale). Three configurations (epsilon / sample prediction,
attention with and without the point feature, max pooling).

usage: test_policy.py POLICY_CHECK REFERENCE_DIR
"""
import os, subprocess, sys, tempfile

import numpy as np
import torch

sys.path.insert(0, sys.argv[2])
import omnidp_policy as op  # noqa: E402

check_bin = sys.argv[1]
failures = []
configs = [
    {},
    {"prediction_type": "sample", "attention_uses_feature": False, "frames": 2, "points": 256,
     "stage_dims": [32, 64, 64], "down_dims": [32, 64, 128], "horizon": 16, "inference_steps": 5},
    {"encoder": "maxpool", "frames": 1, "points": 512},  # the ablation baseline
]
for i, cfg in enumerate(configs):
    torch.manual_seed(100 + i)
    p = op.Policy(cfg)
    with torch.no_grad():
        for prm in p.parameters():  # larger than default init: every layer matters
            prm.mul_(1.5).add_(0.02 * torch.randn_like(prm))
        p.action_min.copy_(-torch.rand(p.c["action_dim"]) - 0.5)
        p.action_max.copy_(torch.rand(p.c["action_dim"]) + 0.5)
    d = tempfile.mkdtemp()
    w = f"{d}/weights.h5"
    op.save_weights(p, w)
    q = op.load_weights(w)  # the file round-trips in Python too
    c = p.c
    pts = (torch.rand(1, c["frames"], c["points"], 3) * 2.0 - 1.0) * 0.9
    state = torch.randn(1, c["state_dim"]) * 0.5
    noise = torch.randn(1, c["horizon"], c["action_dim"])
    pts.numpy().astype(np.float32).tofile(f"{d}/points.f32")
    state.numpy().astype(np.float32).tofile(f"{d}/state.f32")
    noise.numpy().astype(np.float32).tofile(f"{d}/noise.f32")
    with torch.no_grad():
        g = q.global_cond(pts, state)[0].numpy()
        den = q.unet(noise, torch.tensor([50]), q.global_cond(pts, state))[0].numpy()
        act = q.sample(pts, state, noise)[0].numpy()
    r = subprocess.run([check_bin, w, d], capture_output=True, text=True)
    if r.returncode != 0:
        failures.append(f"config {i}: policy_check failed: {r.stderr}")
        continue
    for name, ref in (("global", g), ("denoise", den), ("sample", act)):
        got = np.fromfile(f"{d}/{name}.cpp.f32", dtype=np.float32).reshape(ref.shape)
        err = np.abs(got - ref).max() / max(1e-6, np.abs(ref).max())
        print(f"config {i} {name}: shape {ref.shape}, max |C++ - PyTorch| / max|ref| = {err:.2e}")
        if not err <= 1e-4:
            failures.append(f"config {i} {name}: relative error {err:.2e}")
    # A wrong weight must show: perturb one tensor and the outputs differ.
    with torch.no_grad():
        p.unet.final_conv.bias.add_(0.5)
    op.save_weights(p, w)
    subprocess.run([check_bin, w, d], check=True)
    got = np.fromfile(f"{d}/denoise.cpp.f32", dtype=np.float32).reshape(den.shape)
    if np.abs(got - den).max() < 0.1:
        failures.append(f"config {i}: a changed weight did not change the output")
if failures:
    print("FAIL:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("policy: C++ equals PyTorch")
