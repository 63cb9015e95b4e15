#include "commands.h"

int main(int argc, char** argv) { return lvicalib::cli::Main(argc, argv); }
