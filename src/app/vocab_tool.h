// slamdb_vocab: trains the ORB vocabulary of place recognition
// (src/place/vocabulary.h) on the images of one or more folders.
//
//   slamdb_vocab --images DIR [--images DIR ...] --out FILE
//                [--features N=2000] [--branching K=10] [--levels L=5]
//                [--seed S=0]
//
// Every .png/.jpg/.jpeg/.pgm/.bmp file of each folder (sorted by name) gives
// up to N ORB features (the tracker's extractor, 8 levels, scale 1.2); the
// vocabulary tree has K children per node and L levels, and is written
// atomically. Deterministic for the same images and options. The shipped
// data/orb_vocabulary.bin was made this way (docs/place_recognition.md says
// from which images). Exit codes as RunTool: 1 for a missing folder, a folder
// without images or an unreadable image (named), 2 for usage errors.
#pragma once

namespace slamdb {

int RunSlamdbVocab(int argc, char** argv);

}  // namespace slamdb
