// Trains the ORB vocabulary of place recognition; see src/app/vocab_tool.h.
#include "app/vocab_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbVocab(argc, argv); }
