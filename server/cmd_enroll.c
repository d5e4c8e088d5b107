/* cmd_enroll.c — placeholder. */
#include "commands.h"
int cmd_enroll(int argc, char **argv) { (void)argc; (void)argv; return EXIT_FAIL; }
