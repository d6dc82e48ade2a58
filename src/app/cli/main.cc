#include "app/cli/commands.h"
#include "model/common/allocator.h"

int main(int argc, char** argv) {
  mvemcal::KeepFreedMemoryForReuse();
  return mvemcal::RunMvemcal(argc, argv);
}
