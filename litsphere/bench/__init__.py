"""`litsphere bench`: accuracy-against-time measurements of every quality knob (issue 5)."""
