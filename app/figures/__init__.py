"""Figure builders: pure functions from data to a Plotly figure, unit-tested without a browser."""
