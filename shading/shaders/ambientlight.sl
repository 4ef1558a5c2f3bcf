/* ambientlight.sl - non-directional light of constant color and intensity
 * (no illuminate/solar block, so it only feeds ambient()).
 * Written from RISpec 3.2 Appendix A (A.3, "Ambient light source").
 */

light
ambientlight(
    float intensity = 1;
    color lightcolor = 1)
{
    Cl = intensity * lightcolor;
}
