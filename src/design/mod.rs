//! Initial designs: maximin Latin hypercubes, uniform random points (issue 3).
