# DP3 task config for `omnidp export --to dp3-zarr --points 1024 --image ego-depth` (defaults
# otherwise: --state qpos: 43, --action upper: 28). Written after 3D-Diffusion-Policy's own
# config/task/realdex_drill.yaml (commit 47385d9): its RealDexDataset loads data/img (unused in
# training, but required), and DP3's configs use 512-1024 points. Another --state / --action:
# set agent_pos / action to the export's widths.
#
#   cp dp3_omnidp_g1.yaml 3D-Diffusion-Policy/3D-Diffusion-Policy/diffusion_policy_3d/config/task/omnidp_g1.yaml
#   omnidp export --to dp3-zarr DATASET_DIR 3D-Diffusion-Policy/3D-Diffusion-Policy/data/omnidp_g1.zarr --points 1024 --image ego-depth
#   cd 3D-Diffusion-Policy && bash scripts/train_policy.sh dp3 omnidp_g1 0101 0 0
name: omnidp_g1

task_name: omnidp_g1

shape_meta: &shape_meta
  obs:
    point_cloud:
      shape: [1024, 3]
      type: point_cloud
    agent_pos:
      shape: [43]
      type: low_dim
  action:
    shape: [28]

env_runner: null

dataset:
  _target_: diffusion_policy_3d.dataset.realdex_dataset.RealDexDataset
  zarr_path: data/omnidp_g1.zarr
  horizon: ${horizon}
  pad_before: ${eval:'${n_obs_steps}-1'}
  pad_after: ${eval:'${n_action_steps}-1'}
  seed: 42
  val_ratio: 0.02
  max_train_episodes: 90
