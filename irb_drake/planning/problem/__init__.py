"""What a plan is asked: the task, its path and placement, the arm and its
joint path, the velocity profile, the energy and the limits (docs/method.md §2-3)."""
