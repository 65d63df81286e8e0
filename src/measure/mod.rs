//! Measurement: the angle of repose from silhouettes of the pile, and from 3D positions.
