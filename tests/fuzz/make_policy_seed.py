"""Writes the seed of fuzz_policy_weights: a policy weight file of the reference model with the
smallest sensible sizes (a few KiB), so that the fuzzer mutates a real layout quickly.
Usage: /usr/bin/python3 make_policy_seed.py OUT.h5 [WALKING.h5] (run from anywhere; uses
inference/python). WALKING.h5: the same sizes with the loco columns (action_layout
"upper,loco_velocity,loco_height"), every output pinned by action_min = action_max: the 28
targets 0 rad, vx 0.2 m/s, vy 0, dyaw 0.3 rad/s, height 0.76 m, commanded."""
import os, sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "inference", "python"))
import torch  # noqa: E402
from omnidp_policy import Policy, save_weights  # noqa: E402

torch.manual_seed(0)
tiny = {"frames": 1, "points": 8, "stage_dims": [4], "feature_dim": 4, "attention_hidden": 4,
        "horizon": 4, "step_embed_dim": 4, "down_dims": [4], "kernel_size": 3, "n_groups": 2,
        "train_timesteps": 10, "inference_steps": 2, "state_dim": 43, "action_dim": 28}
save_weights(Policy(tiny), sys.argv[1])
if len(sys.argv) > 2:
    walking = Policy(dict(tiny, action_dim=33, action_layout="upper,loco_velocity,loco_height"))
    pinned = torch.tensor([0.0] * 28 + [0.2, 0.0, 0.3, 0.76, 1.0])
    walking.action_min.copy_(pinned)
    walking.action_max.copy_(pinned)
    save_weights(walking, sys.argv[2])
