// Re-tuned heuristic constants for the default physics settings. Written by
// `walker-lab tune-heuristic` (see docs/PHYSICS.md for the search and its figures).
const TUNED: HeuristicParams = HeuristicParams::PUBLISHED;
