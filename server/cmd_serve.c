/* cmd_serve.c — placeholder until the daemon lands. */
#include "commands.h"
int cmd_serve(int argc, char **argv) { (void)argc; (void)argv; return EXIT_FAIL; }
