"""Beyond the chapter: nonlinear refinement, uncertainty, rendering and corner finding, the
planar (chessboard) method and the photo-folder steps, real data sets, and the noise experiments
and studies built on the chapter's methods.  Imports the chapter's methods, never the course
tooling at module level."""
