"""``python -m hybrid.examples``: the bouncing-ball demo (see bouncing_ball.main)."""

from .bouncing_ball import main

main()
