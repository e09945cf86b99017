"""MuJoCo simulation of ARE robots: model builder, arenas, tasks, controllers."""
