"""What many plans answer: the energy-time curve, placement maps, the
time-optimal cross-check, and the planner's measurements (docs/method.md §4.1-4.2)."""
