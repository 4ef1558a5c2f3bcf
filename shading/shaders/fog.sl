/* fog.sl - exponential fog: blends the ray color toward a background color
 * (and the opacity toward opaque) by 1 - exp(-length(I) / distance).
 * Written from RISpec 3.2 Appendix A (A.4, "Fog shader").
 */

volume
fog(
    float distance = 1;
    color background = 0)
{
    float d;

    d = 1 - exp(-length(I) / distance);
    Ci = mix(Ci, background, d);
    Oi = mix(Oi, color(1, 1, 1), d);
}
