"""Experiments run on the bench: the paper's Section 5 task (paper), the robustness cases
(robustness), the wire's resolution (wire_resolution), speed figures (benchmark), the golden
inputs of the Cortex-M4F proof (arm_golden), and what they produce (metrics, figures, records)."""
