//! (being implemented: planner core part 2)
