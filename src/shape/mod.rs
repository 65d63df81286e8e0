//! Seed shapes: ellipsoid, peanut kernel, closed triangle mesh (STL).
