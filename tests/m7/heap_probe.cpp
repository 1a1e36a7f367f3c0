// Deliberately allocates, to show the Cortex-M7 link refusing it (tests/py/test_m7.py builds this target
// and expects "undefined reference to `__wrap_malloc'" and "`__wrap__Znwj'": operator new(unsigned)).
#include <cstdlib>

extern "C" {
#include "core/door_mode.h"
}

vi_door_mode *volatile kept_mode;  // volatile: the compiler may not elide the allocations
int *volatile kept_int;

int main()
{
    kept_mode = static_cast<vi_door_mode *>(std::malloc(sizeof(vi_door_mode)));
    kept_int = new int(1);
    return kept_mode != nullptr && *kept_int == 1 ? 0 : 1;
}
