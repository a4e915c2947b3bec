#!/usr/bin/env python3
"""Reference numbers from evo's own code (not part of the build or the tests).

usage: evo_reference.py EVO_CHECKOUT EVO_TESTDATA_DIR > evo_reference.json
Uses evo.core (sync.associate_trajectories, PoseTrajectory3D.align = Umeyama, metrics.APE); only the
file readers are re-stated here (three lines each, evo's conventions) because evo.tools.file_interface
imports rosbags, which Debian does not package. Needs python3-numpy and python3-scipy.
"""
import sys, types, json
sys.path.insert(0, sys.argv[1])
import numpy as np
from evo.core.trajectory import PoseTrajectory3D, PosePath3D
class fi:  # file readers in evo's own conventions (evo/tools/file_interface.py), without rosbags
    @staticmethod
    def read_tum_trajectory_file(p):
        m = np.loadtxt(p, comments='#')
        return PoseTrajectory3D(m[:, 1:4], np.roll(m[:, 4:8], 1, axis=1), m[:, 0])
    @staticmethod
    def read_euroc_csv_trajectory(p):
        m = np.loadtxt(p, delimiter=',', comments='#')
        return PoseTrajectory3D(m[:, 1:4], m[:, 4:8], m[:, 0] * 1e-9)
    @staticmethod
    def read_kitti_poses_file(p):
        m = np.loadtxt(p)
        poses = [np.vstack([r.reshape(3, 4), [0, 0, 0, 1]]) for r in m]
        return PosePath3D(poses_se3=poses)
from evo.core import sync, metrics
import copy
D = sys.argv[2].rstrip('/') + '/'
out = {}
def ape(name, ref, est, align, correct_scale, rel=None):
    est = copy.deepcopy(est)
    if align: est.align(ref, correct_scale=correct_scale)
    r = {}
    for pr, key in [(metrics.PoseRelation.translation_part, 'trans'), (metrics.PoseRelation.rotation_angle_deg, 'rot_deg')]:
        m = metrics.APE(pr); m.process_data((ref, est)); s = m.get_all_statistics()
        r[key] = {k: float(s[k]) for k in ['rmse', 'mean', 'median', 'max']}
    r['matched'] = ref.num_poses
    out[name] = r
gt = fi.read_euroc_csv_trajectory(D + 'V102_groundtruth.csv'); es = fi.read_tum_trajectory_file(D + 'V102.txt')
g, e = sync.associate_trajectories(gt, es)  # evo default max_diff 0.01 s
for a, sc, n in [(True, False, 'se3'), (True, True, 'sim3'), (False, False, 'none')]:
    ape('V102_' + n, g, e, a, sc)
g2, e2 = sync.associate_trajectories(gt, es, max_diff=0.02)
ape('V102_se3_tol0.02', g2, e2, True, False)
gt = fi.read_kitti_poses_file(D + 'KITTI_00_gt.txt'); es = fi.read_kitti_poses_file(D + 'KITTI_00_ORB.txt')
ape('KITTI_00_se3', gt, es, True, False); ape('KITTI_00_sim3', gt, es, True, True); ape('KITTI_00_none', gt, es, False, False)
gt = fi.read_tum_trajectory_file(D + 'freiburg1_xyz-groundtruth.txt'); es = fi.read_tum_trajectory_file(D + 'freiburg1_xyz-rgbdslam.txt')
g, e = sync.associate_trajectories(gt, es)
ape('fr1_xyz_se3', g, e, True, False); ape('fr1_xyz_sim3', g, e, True, True)
print(json.dumps(out, indent=1))
