/* cmd_search.c — placeholder. */
#include "commands.h"
int cmd_search(int argc, char **argv) { (void)argc; (void)argv; return EXIT_FAIL; }
