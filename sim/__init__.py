"""sim layer of tmpd."""
