"""Static HTML reports and plots."""
