// The ORB vocabulary shipped in data/orb_vocabulary.bin (10 children per
// node, 5 levels, 69,721 words; trained by tools/train_vocabulary.sh on the
// sample images of Debian's opencv-doc, none of the evaluation sequences),
// built into the library so that tools find it wherever they are installed.
#pragma once

#include "place/vocabulary.h"

namespace slamdb {

// Parsed on first use (thread-safe); throws InputError if the built-in copy
// is damaged (a build problem).
const Vocabulary& ShippedVocabulary();

}  // namespace slamdb
