"""The paper's scenario (section 5): from the start to the goal past a pillar and a scanned ball."""

from mobman_pin import paper_scenario, run_scenario

run = run_scenario(paper_scenario())  # the compiled engine where it can run, else Pinocchio's
print(run.result.message, "on the", run.engine_name, "engine")
summary = run.result.summary()
print("largest torque / its limit:", round(max(summary["limits"]["max_torque_ratio"].values()), 3))
