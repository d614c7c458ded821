"""offsite's benchmark harness: jobs, caching, summaries, reports, history.

The heavy work is done by build/offsite subcommands; this package only orchestrates
them: every (scene, planner, configuration, seed) is one job made of steps (proxy, plan,
render, mvs, evaluate), each cached under results/cache/ by a content hash of its inputs
and of the offsite binary, so finished work is reused and interrupted runs resume.
"""
