"""The paper's Section 7 experiments: run measures, their aggregation, figures, report."""
