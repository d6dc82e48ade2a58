#include "app/cli/commands.h"

int main(int argc, char** argv) { return mvemcal::RunMvemcal(argc, argv); }
