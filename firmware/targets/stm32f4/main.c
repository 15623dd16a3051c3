/* STM32F405 entry: bring the board up, then hand over to the application. */
#include "app.h"
#include "target.h"

int main(void)
{
    board_init();
    return app_main();
}
