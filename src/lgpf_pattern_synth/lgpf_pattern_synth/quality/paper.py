"""Reference figures from the LGPF paper (IROS 2024), Table II: CLIP score (mean, std) of
LLM-generated patterns. Copied from the paper (also in shared/reference/paper_results.yaml) so the
harness can print them beside our numbers; they are the paper's results, not ours."""

TABLE_II_SHAPES = ("ellipse", "E", "K", "R", "Z")
TABLE_II = {
    "ChatGPT-4": ((0.922, 0.068), (0.972, 0.034), (0.992, 0.007), (0.902, 0.150), (0.931, 0.110)),
    "ChatGPT-3.5": ((0.513, 0.383), (0.253, 0.094), (0.306, 0.161), (0.257, 0.122), (0.327, 0.190)),
    "Mixtral-8x7b": ((0.724, 0.354), (0.358, 0.092), (0.184, 0.089), (0.162, 0.050), (0.233, 0.118)),
    "LLaMA-2-70B": ((0.484, 0.294), (0.427, 0.193), (0.270, 0.112), (0.235, 0.157), (0.264, 0.144)),
}


def table_ii(model, shape):
    """(mean, std) the paper reports for `model` on `shape` ("ellipse", "E", ...), or None."""
    try:
        return TABLE_II[model][TABLE_II_SHAPES.index(shape)]
    except (KeyError, ValueError):
        return None
