// Checkpoints hold the whole dynamic state: bodies, walls, contact candidates with their history,
// the broad phase's reference positions (so a resumed run rebuilds its lists at the same steps)
// and the scene's own state as an opaque block. A resumed run ends bit-for-bit like an
// uninterrupted one (tested).
#pragma once

#include "io/binary.h"
#include "solver/broadphase.h"
#include "solver/world.h"

namespace ss::io {

/// Writes the world and broad-phase state.
void write_world_state(BinWriter& out, const World& w, const BroadPhase& bp);
/// Reads into a world that was built from the same case (same templates, bodies, walls).
void read_world_state(BinReader& in, World& w, BroadPhase& bp);

}  // namespace ss::io
