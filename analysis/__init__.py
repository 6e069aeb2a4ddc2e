"""analysis layer of tmpd."""
