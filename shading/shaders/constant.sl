/* constant.sl - flat, unlit surface: the surface color scaled by opacity.
 * Written from RISpec 3.2 Appendix A (A.2, "Constant surface").
 */

surface
constant()
{
    Oi = Os;
    Ci = Os * Cs;
}
