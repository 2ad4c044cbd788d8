#!/usr/bin/env python3
"""Joint angles (degrees, for `scene render --joints`) that put the tip camera `ahead` metres in front
of the base centre at `height` metres, pitched `pitch_down` degrees below horizontal, using the planar
geometry of the default robot (scenes/robot_model.h). For documentation images; the tools' own IK
lives in the control module.

usage: scripts/arm_pose.py AHEAD HEIGHT [PITCH_DOWN_DEG]
"""
import math
import sys

MAST_X, SHOULDER_Z, UPPER, FORE, WRIST, CAM = -0.12, 0.80, 0.60, 0.55, 0.08, 0.06


def solve(ahead, height, pitch_down_deg=0.0):
    a = math.radians(90.0 + pitch_down_deg)  # camera axis angle from vertical
    back = 2 * WRIST + CAM
    wx = ahead - MAST_X - back * math.sin(a)
    wz = height - SHOULDER_Z - back * math.cos(a)
    c = (wx * wx + wz * wz - UPPER ** 2 - FORE ** 2) / (2 * UPPER * FORE)
    if abs(c) > 1:
        sys.exit("out of reach")
    q3 = math.acos(c)
    q2 = math.atan2(wx, wz) - math.atan2(FORE * math.sin(q3), UPPER + FORE * math.cos(q3))
    q4 = a - q2 - q3
    q4 = math.atan2(math.sin(q4), math.cos(q4))
    return [0.0, math.degrees(q2), math.degrees(q3), math.degrees(q4), 0.0, 0.0]


if __name__ == "__main__":
    args = [float(v) for v in sys.argv[1:]]
    print(",".join(f"{q:.2f}" for q in solve(*args)))
