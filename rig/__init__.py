"""rig layer of tmpd."""
