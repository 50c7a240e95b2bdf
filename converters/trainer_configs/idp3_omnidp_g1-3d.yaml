# iDP3 task config for `omnidp export --to dp3-zarr` with the defaults (--state qpos: 43,
# --action upper: 28, --points 4096). Written after Improved-3D-Diffusion-Policy's own
# config/task/gr1_dex-3d.yaml (commit f5b27fa); only the dimensions, name and path differ.
# Our clouds are xyz in the MID-360's frame: [4096, 3] (idp3.yaml's use_pc_color: false keeps
# xyz only anyway). Another --state / --action: set agent_pos / action to the export's widths
# (the export's summary line prints "state S, action A").
#
#   cp idp3_omnidp_g1-3d.yaml Improved-3D-Diffusion-Policy/Improved-3D-Diffusion-Policy/diffusion_policy_3d/config/task/omnidp_g1-3d.yaml
#   cd Improved-3D-Diffusion-Policy/Improved-3D-Diffusion-Policy
#   python train.py --config-name=idp3.yaml task=omnidp_g1-3d \
#     hydra.run.dir=data/outputs/omnidp_g1-3d-idp3_seed0 training.seed=0 training.device=cuda:0 \
#     exp_name=omnidp_g1-3d-idp3 logging.mode=offline checkpoint.save_ckpt=True \
#     task.dataset.zarr_path=/absolute/path/to/demos.zarr
name: omnidp_g1

shape_meta: &shape_meta
  obs:
    point_cloud:
      shape: [4096, 3]
      type: point_cloud
    agent_pos:
      shape: [43]
      type: low_dim
  action:
    shape: [28]

dataset:
  _target_: diffusion_policy_3d.dataset.gr1_dex_dataset_3d.GR1DexDataset3D
  zarr_path: data/omnidp_g1.zarr
  horizon: ${horizon}
  pad_before: ${eval:'${n_obs_steps}-1'}
  pad_after: ${eval:'${n_action_steps}-1'}
  seed: 42
  val_ratio: 0.00
  max_train_episodes: 90
  num_points: ${policy.pointcloud_encoder_cfg.num_points}
