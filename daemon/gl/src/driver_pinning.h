// Under AddressSanitizer (LeakSanitizer's leak check at exit), keeps the GL driver's shared objects
// loaded until the process ends; in other builds pin_gl_driver_for_leak_check does nothing.
//
// Why: libglvnd dlopens Mesa (libEGL_mesa, the DRI driver, OSMesa's Gallium) and its exit handlers
// dlclose them before LeakSanitizer looks. The driver keeps process-lifetime allocations on purpose,
// and it is built without frame pointers, so their stacks are malloc plus one frame in the driver:
// once the driver is unloaded that frame is "<unknown module>", which no suppression can name.
// Pinned (RTLD_NODELETE) the frame keeps its module's name, and tests/sanitizers/lsan.supp's entries
// for Mesa and LLVM match it; a leak allocated by project code is still reported.
#pragma once

namespace envmap::gl {

// Called after a context is made (the driver is loaded by then); cheap, and safe to call again.
void pin_gl_driver_for_leak_check();

}  // namespace envmap::gl
