"""The experiments of both papers on one footing.

Each paper's experiment is one driver of five stages, a module each, with the same entry points (the CLIs
guided_experiment, door_experiment and stance_study, and the sweep, only parse arguments and call them):

    <x>_plan      plan / prepare the typed runs (guided_plan.Job, door_plan.DoorRun) and the plan; scenes and configs
                                 written; a scene or config the experiment cannot use raises (PlanError, DoorError)
    <x>_run       execute / run_all   every run in lock-step over a bus of its own, checked as it ends
    <x>_analysis  metrics / measure   pure, per run: its logs in, its row of metrics.json out
    <x>_report    report(...)    the tables and the claims (lines, claims.json records)
    <x>_figures   figures(...)   the figures (plots.save), their file names

with x = guided (paper 2) or door (paper 1). Beside them: the comparisons behind every verdict (stats), the claims
registry's types (registry), and each paper's claims as the paper states them with their judges (paper1_claims,
paper1_judge; paper2_claims, paper2_samples, paper2_judge)."""

STAGES = {
    "plan": ("plan", "prepare"),
    "run": ("execute", "run_all"),
    "analysis": ("metrics", "measure"),
    "report": "report",
    "figures": "figures",
}
