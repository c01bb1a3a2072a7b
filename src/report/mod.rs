//! Tables, SVG plots and the HTML report of a run folder (issue 5).
