#!/usr/bin/env python3
"""Independent reference for compiler::robot: Pinocchio (pip package `pin`) on the same URDF.

Usage: pinocchio_check.py URDF < states.txt > results.txt
Each input line: base position (3), base quaternion x y z w (4), base linear velocity (world, 3),
base angular velocity (world, 3), base linear acceleration (world, second derivative of the position,
3), base angular acceleration (world, 3), then q, qd, qdd (14 each) in the order of the first line's
joint names (the first input line is `names j1 j2 ... j14`).
Each output line: joint torques (14, same order), base force (world, 3), base moment about the pelvis
origin (world, 3), CoM (3), linear momentum (3), angular momentum about the CoM (3).
"""
import sys
import numpy as np
import pinocchio as pin

model = pin.buildModelFromUrdf(sys.argv[1], pin.JointModelFreeFlyer())
data = model.createData()
lines = sys.stdin.read().split("\n")
names = lines[0].split()[1:]
idx_q = [model.joints[model.getJointId(n)].idx_q for n in names]
idx_v = [model.joints[model.getJointId(n)].idx_v for n in names]
for line in lines[1:]:
    if not line.strip():
        continue
    x = [float(t) for t in line.split()]
    p, quat = np.array(x[0:3]), np.array(x[3:7])
    vw, ww, aw, alw = (np.array(x[7 + 3 * k:10 + 3 * k]) for k in range(4))
    qj, qdj, qddj = x[19:33], x[33:47], x[47:61]
    R = pin.Quaternion(quat[3], quat[0], quat[1], quat[2]).toRotationMatrix()
    q = np.zeros(model.nq)
    v = np.zeros(model.nv)
    a = np.zeros(model.nv)
    q[0:3], q[3:7] = p, quat
    vb, wb = R.T @ vw, R.T @ ww
    v[0:3], v[3:6] = vb, wb
    # Pinocchio's free-flyer acceleration is the derivative of the body-frame velocity.
    a[0:3] = R.T @ aw - np.cross(wb, vb)
    a[3:6] = R.T @ alw
    for k in range(14):
        q[idx_q[k]], v[idx_v[k]], a[idx_v[k]] = qj[k], qdj[k], qddj[k]
    tau = pin.rnea(model, data, q, v, a)
    f_world = R @ tau[0:3]
    n_world = R @ tau[3:6]
    com = pin.centerOfMass(model, data, q, v)
    pin.computeCentroidalMomentum(model, data, q, v)
    hg = data.hg
    out = [tau[idx_v[k]] for k in range(14)] + list(f_world) + list(n_world) + list(com) + list(hg.linear) + list(hg.angular)
    print(" ".join(repr(float(t)) for t in out))
