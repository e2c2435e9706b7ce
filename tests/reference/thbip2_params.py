#!/usr/bin/env python3
"""Derive THBIP-II's link masses, centres of mass and inertias from human segment data and write
stdlib/robots/thbip2/thbip2.urdf. Run from the repo root: python3 tests/reference/thbip2_params.py

Sources (see stdlib/robots/thbip2/README.md):
  * P. de Leva, "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters",
    J. Biomech. 29(9), 1996, Table 4 (male): mass fractions, CoM positions and radii of gyration
    as a fraction of segment length, segment lengths for a 1.741 m stature.
  * THBIP-II (Xia et al. 2008): 0.70 m, 18 kg, 6 DOF per leg, 15-rigid-body model, arms rigid.
"""
import math, sys

STATURE_REF = 1.741        # de Leva's reference male stature, m
STATURE = 0.70             # THBIP-II, m
MASS = 18.0                # THBIP-II, kg
S = STATURE / STATURE_REF  # length scale

# de Leva 1996 Table 4, male: mass %, length mm, CoM % from the proximal end,
# radii of gyration % of length about the sagittal (x), transverse (y) and longitudinal (z) axes.
DELEVA = {
    "head":     (6.94, 203.3, 59.76, (36.2, 37.6, 31.2)),   # vertex -> cervicale (CoM from vertex)
    "trunk":    (43.46, 531.9, 44.86, (32.8, 30.6, 16.9)),  # cervicale -> mid-hip (CoM from cervicale)
    "upperarm": (2.71, 281.7, 57.72, (28.5, 26.9, 15.8)),
    "forearm":  (1.62, 268.9, 45.74, (27.6, 26.5, 12.1)),
    "hand":     (0.61, 86.2, 79.00, (62.8, 51.3, 40.1)),
    "thigh":    (14.16, 422.2, 40.95, (32.9, 32.9, 14.9)),
    "shank":    (4.33, 434.0, 44.59, (25.5, 24.9, 10.3)),
    "foot":     (1.37, 258.1, 44.15, (25.7, 24.5, 12.4)),
}

def seg(name):
    pct, length_mm, com_pct, radii = DELEVA[name]
    m = MASS * pct / 100.0
    L = length_mm / 1000.0 * S
    I = tuple(m * (r / 100.0 * L) ** 2 for r in radii)
    return m, L, com_pct / 100.0, I

def combine(parts):
    """parts: (mass, com_z, (Ixx, Iyy, Izz) about own CoM), all CoMs on the z axis."""
    m = sum(p[0] for p in parts)
    z = sum(p[0] * p[1] for p in parts) / m
    I = [0.0, 0.0, 0.0]
    for pm, pz, pI in parts:
        d2 = (pz - z) ** 2
        I[0] += pI[0] + pm * d2
        I[1] += pI[1] + pm * d2
        I[2] += pI[2]
    return m, z, tuple(I)

def box(m, x, y, z):
    return (m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12)

# ---- robot geometry (m); the reasons are in README.md
HIP_Y = 0.055          # pelvis origin -> hip yaw axis, lateral
HIP_YAW_Z = -0.035     # pelvis origin -> hip yaw joint, vertical
HIP_ROLL_Z = -0.035    # hip yaw joint -> hip centre (roll/pitch axes), along the yaw axis
THIGH = 0.170          # hip centre -> knee axis   (de Leva thigh 422.2 mm x S = 0.1698)
SHANK = 0.175          # knee axis -> ankle axes   (de Leva shank 434.0 mm x S = 0.1745)
ANKLE_H = 0.035        # ankle axes -> sole underside
SHOULDER_Y = 0.095
SHOULDER_Z = 0.125
HEEL, TOE, INNER, OUTER = 0.045, 0.085, 0.030, 0.045
SOLE_L, SOLE_W = HEEL + TOE, INNER + OUTER
PELVIS_Z0 = ANKLE_H + SHANK + THIGH - HIP_ROLL_Z - HIP_YAW_Z   # pelvis origin height, legs straight
TOP = STATURE - PELVIS_Z0                                       # pelvis origin -> top of head

links = {}
# pelvis = trunk + head + pelvis, one body (the paper's body 0/trunk)
mh, Lh, ch, Ih = seg("head")
mt, Lt, ct, It = seg("trunk")
hip_centre_z = HIP_YAW_Z + HIP_ROLL_Z            # mid-hip in the pelvis frame
trunk_com = hip_centre_z + (1 - ct) * Lt          # trunk CoM above mid-hip
head_com = hip_centre_z + Lt + (1 - ch) * Lh      # head CoM above cervicale
links["pelvis"] = combine([(mt, trunk_com, It), (mh, head_com, Ih)])

# arm = upper arm + forearm + hand hanging straight down from the shoulder axis
mu, Lu, cu, Iu = seg("upperarm")
mf, Lf, cf, If = seg("forearm")
mn, Ln, cn, In = seg("hand")
links["arm"] = combine([(mu, -cu * Lu, Iu), (mf, -(Lu + cf * Lf), If), (mn, -(Lu + Lf + cn * Ln), In)])
ARM_LEN = Lu + Lf + Ln

# leg: de Leva's thigh mass is shared by the hip yaw housing, the hip roll/pitch gimbal and the thigh
mT, LT, cT, IT = seg("thigh")
M_YAW, M_ROLL = 0.20, 0.35
links["hip_yaw_link"] = (M_YAW, HIP_ROLL_Z / 2, box(M_YAW, 0.04, 0.04, 0.035))
links["hip_roll_link"] = (M_ROLL, 0.0, box(M_ROLL, 0.05, 0.05, 0.05))
mth = mT - M_YAW - M_ROLL
links["thigh"] = (mth, -cT * THIGH, tuple(i * mth / mT * (THIGH / LT) ** 2 for i in IT))
mS, LS, cS, IS = seg("shank")
links["shank"] = (mS, -cS * SHANK, tuple(i * (SHANK / LS) ** 2 for i in IS))
# de Leva's foot mass is shared by the ankle cross and the foot (sole plate + F/T sensor)
mF, LF, cF, IF = seg("foot")
M_ANKLE = 0.08
links["ankle_link"] = (M_ANKLE, 0.0, box(M_ANKLE, 0.03, 0.03, 0.03))
mfoot = mF - M_ANKLE
FOOT_COM = (-HEEL + cF * SOLE_L, 0.0, -ANKLE_H / 2)   # de Leva's 44.15 % from the heel
links["foot"] = (mfoot, FOOT_COM, box(mfoot, SOLE_L, SOLE_W, ANKLE_H))

# round to 0.1 g and let the pelvis absorb the rounding so the total is exactly MASS
def r4(x):
    return round(x, 4)
total_other = 2 * sum(r4(links[k][0]) for k in ["arm", "hip_yaw_link", "hip_roll_link", "thigh", "shank", "ankle_link", "foot"])
pm, pz, pI = links["pelvis"]
links["pelvis"] = (round(MASS - total_other, 4), pz, pI)

LIMITS = {  # lower, upper (rad), velocity (rad/s), effort (N m)
    "l_hip_yaw": (-0.5, 0.8, 6.0, 10.0), "r_hip_yaw": (-0.8, 0.5, 6.0, 10.0),
    "l_hip_roll": (-0.35, 0.6, 6.0, 30.0), "r_hip_roll": (-0.6, 0.35, 6.0, 30.0),
    "hip_pitch": (-1.9, 0.5, 6.0, 30.0), "knee": (0.0, 2.3, 6.0, 30.0),
    "ankle_pitch": (-1.0, 0.8, 6.0, 30.0), "ankle_roll": (-0.45, 0.45, 6.0, 20.0),
    "shoulder_pitch": (-2.5, 1.0, 6.0, 5.0),
}

def lim(side, j):
    return LIMITS.get(f"{side}_{j}", LIMITS.get(j))

def f(x):
    s = f"{x:.6f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s

def inertial(name, com, I):
    if not isinstance(com, tuple):
        com = (0.0, 0.0, com)
    m = links[name][0]
    return (f'    <inertial>\n      <origin xyz="{f(com[0])} {f(com[1])} {f(com[2])}" rpy="0 0 0"/>\n'
            f'      <mass value="{f(m)}"/>\n'
            f'      <inertia ixx="{I[0]:.6e}" ixy="0" ixz="0" iyy="{I[1]:.6e}" iyz="0" izz="{I[2]:.6e}"/>\n'
            f'    </inertial>\n')

out = []
w = out.append
w('<?xml version="1.0"?>\n')
w('<!-- THBIP-II, 0.70 m / 18 kg infant-size biped (Xia et al., Robotica 26(1) 2008).\n'
  '     Generated by tests/reference/thbip2_params.py from de Leva (1996) segment data scaled to\n'
  '     0.70 m; see README.md beside this file for the source of every number.\n'
  '     Zero pose: legs straight, every joint axis aligned with the pelvis frame\n'
  '     (x forward, y left, z up; hip yaw about z, roll about x, pitch about y). -->\n')
w('<robot name="thbip2">\n')
pm, pz, pI = links["pelvis"]
w('  <link name="pelvis">\n' + inertial("pelvis", pz, pI))
w(f'    <visual>\n      <origin xyz="0 0 {f((TOP + hip_centre_z) / 2)}" rpy="0 0 0"/>\n'
  f'      <geometry><box size="0.10 0.15 {f(TOP - hip_centre_z)}"/></geometry>\n    </visual>\n')
w('  </link>\n')

def link(name, kind, visual):
    m, com, I = links[kind]
    w(f'  <link name="{name}">\n' + inertial(kind, com, I) + visual + '  </link>\n')

def joint(name, parent, child, xyz, axis, side, kind):
    lo, hi, vel, eff = lim(side, kind)
    w(f'  <joint name="{name}" type="revolute">\n    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
      f'    <origin xyz="{" ".join(f(v) for v in xyz)}" rpy="0 0 0"/>\n    <axis xyz="{axis}"/>\n'
      f'    <limit lower="{f(lo)}" upper="{f(hi)}" velocity="{f(vel)}" effort="{f(eff)}"/>\n  </joint>\n')

def vbox(xyz, size):
    return (f'    <visual>\n      <origin xyz="{" ".join(f(v) for v in xyz)}" rpy="0 0 0"/>\n'
            f'      <geometry><box size="{" ".join(f(v) for v in size)}"/></geometry>\n    </visual>\n')

for side, sy in (("l", 1.0), ("r", -1.0)):
    lat_centre = sy * (OUTER - INNER) / 2     # sole centre is offset outward from the ankle
    link(f"{side}_hip_yaw_link", "hip_yaw_link", vbox((0, 0, HIP_ROLL_Z / 2), (0.04, 0.04, 0.035)))
    link(f"{side}_hip_roll_link", "hip_roll_link", vbox((0, 0, 0), (0.05, 0.05, 0.05)))
    link(f"{side}_thigh", "thigh", vbox((0, 0, -THIGH / 2), (0.05, 0.05, THIGH)))
    link(f"{side}_shank", "shank", vbox((0, 0, -SHANK / 2), (0.045, 0.045, SHANK)))
    link(f"{side}_ankle_link", "ankle_link", vbox((0, 0, 0), (0.03, 0.03, 0.03)))
    m, com, I = links["foot"]
    w(f'  <link name="{side}_foot">\n' + inertial("foot", (com[0], lat_centre * 0, com[2]), I))
    sole_xyz = ((TOE - HEEL) / 2, lat_centre, -ANKLE_H + 0.005)
    w(vbox(sole_xyz, (SOLE_L, SOLE_W, 0.01)))
    w(f'    <collision>\n      <origin xyz="{" ".join(f(v) for v in sole_xyz)}" rpy="0 0 0"/>\n'
      f'      <geometry><box size="{f(SOLE_L)} {f(SOLE_W)} 0.01"/></geometry>\n    </collision>\n')
    w('  </link>\n')
    link(f"{side}_arm", "arm", vbox((0, 0, -ARM_LEN / 2), (0.04, 0.04, ARM_LEN)))

    joint(f"{side}_hip_yaw", "pelvis", f"{side}_hip_yaw_link", (0, sy * HIP_Y, HIP_YAW_Z), "0 0 1", side, "hip_yaw")
    joint(f"{side}_hip_roll", f"{side}_hip_yaw_link", f"{side}_hip_roll_link", (0, 0, HIP_ROLL_Z), "1 0 0", side, "hip_roll")
    joint(f"{side}_hip_pitch", f"{side}_hip_roll_link", f"{side}_thigh", (0, 0, 0), "0 1 0", side, "hip_pitch")
    joint(f"{side}_knee", f"{side}_thigh", f"{side}_shank", (0, 0, -THIGH), "0 1 0", side, "knee")
    joint(f"{side}_ankle_pitch", f"{side}_shank", f"{side}_ankle_link", (0, 0, -SHANK), "0 1 0", side, "ankle_pitch")
    joint(f"{side}_ankle_roll", f"{side}_ankle_link", f"{side}_foot", (0, 0, 0), "1 0 0", side, "ankle_roll")
    joint(f"{side}_shoulder_pitch", "pelvis", f"{side}_arm", (0, sy * SHOULDER_Y, SHOULDER_Z), "0 1 0", side, "shoulder_pitch")
w('</robot>\n')

if "--table" in sys.argv:
    print(f"scale {S:.5f}; pelvis origin height (legs straight) {PELVIS_Z0:.4f} m; top {TOP:.4f} m above it; arm {ARM_LEN:.4f} m")
    tot = 0.0
    for k, (m, com, I) in links.items():
        n = 1 if k == "pelvis" else 2
        tot += n * round(m, 4)
        print(f"| {k} | {n} | {m:.4f} | {com} | {I[0]:.3e} {I[1]:.3e} {I[2]:.3e} |")
    print("total", round(tot, 6))
else:
    open("stdlib/robots/thbip2/thbip2.urdf", "w").write("".join(out))
