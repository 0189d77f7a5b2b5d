"""Reports: tables, charts and sheets rebuilt from metrics.csv."""
