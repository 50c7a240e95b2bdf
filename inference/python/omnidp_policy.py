"""Reference definition of the omnidp policy in PyTorch (the C++ module in inference/ must give
the same outputs for the same weights, inputs and noise; docs/inference.md).

Observation: the last T LiDAR frames (P points each, as prepared by omnidp's crop + sample) and
the 43-D joint state. Encoder: per-point MLP stages with max pooling across stages (iDP3-style),
then Time-Aware Attention Pooling over all T*P points with each point's normalised age (newest 0,
oldest 1), or ("encoder": "maxpool", the ablation baseline, trained with T = 1) max pooling over the
points. Decoder: a 1-D temporal conv U-Net with FiLM conditioning (diffusion policy), sampled
with DDIM; actions are normalised to [-1, 1] by per-joint limits.

Weight file (HDF5): every state_dict tensor at its key with "." replaced by "/", float32; the
root attribute "config" holds the JSON config; "action_min"/"action_max" datasets [A].
"""
import json, math

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

DEFAULT_CONFIG = {
    "frames": 3,             # T: frames in the observation window
    "points": 1024,          # P: points per frame fed to the encoder
    "stage_dims": [64, 128],
    "feature_dim": 128,      # per-point feature and global feature width
    "attention_hidden": 64,
    "attention_uses_feature": True,  # logit from [feature, age] (else from age only)
    "encoder": "tap",        # "tap": attention pooling; "maxpool": max over the points, no attention
    "state_dim": 43,
    "action_dim": 28,
    "action_layout": "upper",  # the export's --action: "upper" (28) or "upper,loco_velocity,loco_height" (33)
    "horizon": 16,
    "step_embed_dim": 64,
    "down_dims": [64, 128],
    "kernel_size": 5,
    "n_groups": 8,
    "train_timesteps": 100,
    "inference_steps": 10,
    "prediction_type": "epsilon",  # or "sample"
    "clip_sample": True,
}


class PointEncoder(nn.Module):
    def __init__(self, c):
        super().__init__()
        dims = c["stage_dims"]
        self.stages = nn.ModuleList()
        prev = 3
        for i, d in enumerate(dims):
            self.stages.append(nn.ModuleDict({"linear": nn.Linear(prev if i == 0 else 2 * prev, d), "norm": nn.LayerNorm(d)}))
            prev = d
        self.project = nn.Linear(prev, c["feature_dim"])
        if c["encoder"] not in ("tap", "maxpool"):
            raise ValueError(f"encoder must be 'tap' or 'maxpool', not {c['encoder']!r}")
        self.maxpool = c["encoder"] == "maxpool"
        if not self.maxpool:
            a_in = c["feature_dim"] + 1 if c["attention_uses_feature"] else 1
            self.attention = nn.ModuleDict({"hidden": nn.Linear(a_in, c["attention_hidden"]),
                                            "logit": nn.Linear(c["attention_hidden"], 1)})
        self.out_norm = nn.LayerNorm(c["feature_dim"])
        self.uses_feature = c["attention_uses_feature"]

    def forward(self, points, age):
        """points [B, N, 3] (N = T*P), age [B, N] in [0, 1] -> global feature [B, D]"""
        x = points
        for i, s in enumerate(self.stages):
            if i > 0:  # pooling across stages: each point sees the window's max feature
                x = torch.cat([x, x.max(dim=1, keepdim=True).values.expand_as(x)], dim=-1)
            x = F.relu(s["norm"](s["linear"](x)))
        f = self.project(x)
        if self.maxpool:
            return self.out_norm(f.max(dim=1).values)
        a_in = torch.cat([f, age.unsqueeze(-1)], dim=-1) if self.uses_feature else age.unsqueeze(-1)
        logits = self.attention["logit"](F.relu(self.attention["hidden"](a_in))).squeeze(-1)
        w = torch.softmax(logits, dim=1)
        return self.out_norm((w.unsqueeze(-1) * f).sum(dim=1))


class SinusoidalPosEmb(nn.Module):
    def __init__(self, dim):
        super().__init__()
        self.dim = dim

    def forward(self, t):
        half = self.dim // 2
        e = math.log(10000) / (half - 1)
        e = torch.exp(torch.arange(half, dtype=torch.float32) * -e)
        e = t.float()[:, None] * e[None, :]
        return torch.cat([e.sin(), e.cos()], dim=-1)


class Conv1dBlock(nn.Module):
    def __init__(self, cin, cout, k, groups):
        super().__init__()
        self.conv = nn.Conv1d(cin, cout, k, padding=k // 2)
        self.norm = nn.GroupNorm(groups, cout)

    def forward(self, x):
        return F.mish(self.norm(self.conv(x)))


class ResBlock(nn.Module):
    def __init__(self, cin, cout, cond_dim, k, groups):
        super().__init__()
        self.block0 = Conv1dBlock(cin, cout, k, groups)
        self.block1 = Conv1dBlock(cout, cout, k, groups)
        self.cond = nn.Linear(cond_dim, 2 * cout)
        self.residual = nn.Conv1d(cin, cout, 1) if cin != cout else nn.Identity()
        self.cout = cout

    def forward(self, x, cond):
        out = self.block0(x)
        sb = self.cond(F.mish(cond)).reshape(-1, 2, self.cout, 1)
        out = sb[:, 0] * out + sb[:, 1]
        return self.block1(out) + self.residual(x)


class UNet1D(nn.Module):
    def __init__(self, c, global_dim):
        super().__init__()
        k, g, dsed = c["kernel_size"], c["n_groups"], c["step_embed_dim"]
        self.step_embed = nn.ModuleDict({"pos": SinusoidalPosEmb(dsed), "fc1": nn.Linear(dsed, 4 * dsed),
                                         "fc2": nn.Linear(4 * dsed, dsed)})
        cond = dsed + global_dim
        dims = [c["action_dim"]] + list(c["down_dims"])
        in_out = list(zip(dims[:-1], dims[1:]))
        self.down = nn.ModuleList()
        for i, (a, b) in enumerate(in_out):
            last = i >= len(in_out) - 1
            self.down.append(nn.ModuleDict({"res0": ResBlock(a, b, cond, k, g), "res1": ResBlock(b, b, cond, k, g),
                                            "sample": nn.Conv1d(b, b, 3, 2, 1) if not last else nn.Identity()}))
        mid = dims[-1]
        self.mid = nn.ModuleList([ResBlock(mid, mid, cond, k, g), ResBlock(mid, mid, cond, k, g)])
        self.up = nn.ModuleList()
        for i, (a, b) in enumerate(reversed(in_out[1:])):
            last = i >= len(in_out) - 1
            self.up.append(nn.ModuleDict({"res0": ResBlock(2 * b, a, cond, k, g), "res1": ResBlock(a, a, cond, k, g),
                                          "sample": nn.ConvTranspose1d(a, a, 4, 2, 1) if not last else nn.Identity()}))
        self.final_block = Conv1dBlock(dims[1], dims[1], k, g)
        self.final_conv = nn.Conv1d(dims[1], c["action_dim"], 1)

    def forward(self, x, t, global_cond):
        """x [B, H, A], t [B] int, global_cond [B, G] -> [B, H, A]"""
        e = self.step_embed
        temb = e["fc2"](F.mish(e["fc1"](e["pos"](t))))
        cond = torch.cat([temb, global_cond], dim=-1)
        x = x.transpose(1, 2)
        skips = []
        for d in self.down:
            x = d["res1"](d["res0"](x, cond), cond)
            skips.append(x)
            x = d["sample"](x)
        for m in self.mid:
            x = m(x, cond)
        for u in self.up:
            x = torch.cat([x, skips.pop()], dim=1)
            x = u["res1"](u["res0"](x, cond), cond)
            x = u["sample"](x)
        return self.final_conv(self.final_block(x)).transpose(1, 2)


def ddim_alphas_cumprod(T):
    def alpha_bar(t):
        return math.cos((t + 0.008) / 1.008 * math.pi / 2) ** 2
    betas = [min(1 - alpha_bar((i + 1) / T) / alpha_bar(i / T), 0.999) for i in range(T)]
    return np.cumprod(1.0 - np.array(betas, dtype=np.float64))


class Policy(nn.Module):
    def __init__(self, config=None):
        super().__init__()
        self.c = dict(DEFAULT_CONFIG, **(config or {}))
        self.encoder = PointEncoder(self.c)
        self.unet = UNet1D(self.c, self.c["feature_dim"] + self.c["state_dim"])
        self.register_buffer("action_min", -torch.ones(self.c["action_dim"]))
        self.register_buffer("action_max", torch.ones(self.c["action_dim"]))

    @staticmethod
    def ages(T, P):
        a = torch.tensor([(T - 1 - k) / (T - 1) if T > 1 else 0.0 for k in range(T)], dtype=torch.float32)
        return a.repeat_interleave(P)  # frames oldest first -> ages 1 .. 0

    def global_cond(self, points, state):
        """points [B, T, P, 3] oldest first, state [B, 43]"""
        B, T, P, _ = points.shape
        age = self.ages(T, P).unsqueeze(0).expand(B, -1)
        return torch.cat([self.encoder(points.reshape(B, T * P, 3), age), state], dim=-1)

    def sample(self, points, state, noise):
        """DDIM, eta 0. noise [B, H, A] -> actions in radians [B, H, A]"""
        c = self.c
        ac = ddim_alphas_cumprod(c["train_timesteps"])
        ratio = c["train_timesteps"] // c["inference_steps"]
        g = self.global_cond(points, state)
        x = noise
        for t in range(c["inference_steps"] - 1, -1, -1):
            t = t * ratio
            out = self.unet(x, torch.full((x.shape[0],), t, dtype=torch.long), g)
            a_t = float(ac[t])
            a_prev = float(ac[t - ratio]) if t - ratio >= 0 else 1.0
            if c["prediction_type"] == "epsilon":
                x0 = (x - math.sqrt(1 - a_t) * out) / math.sqrt(a_t)
            else:
                x0 = out
            if c["clip_sample"]:
                x0 = x0.clamp(-1, 1)
            eps = (x - math.sqrt(a_t) * x0) / math.sqrt(1 - a_t)
            x = math.sqrt(a_prev) * x0 + math.sqrt(1 - a_prev) * eps
        return (x + 1) / 2 * (self.action_max - self.action_min) + self.action_min


def save_weights(policy, path):
    import h5py
    with h5py.File(path, "w") as f:
        f.attrs["config"] = json.dumps(policy.c)
        f.attrs["format"] = "omnidp.policy"
        f.attrs["format_version"] = 1
        for k, v in policy.state_dict().items():
            f.create_dataset(k.replace(".", "/"), data=v.detach().cpu().numpy().astype(np.float32))


def load_weights(path):
    import h5py
    with h5py.File(path, "r") as f:
        p = Policy(json.loads(f.attrs["config"]))  # DEFAULT_CONFIG fills keys older files lack ("encoder")
        sd = {k: torch.from_numpy(f[k.replace(".", "/")][...]) for k in p.state_dict()}
    p.load_state_dict(sd)
    return p
