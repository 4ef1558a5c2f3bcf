/* distantlight.sl - light from infinitely far away, cast along the single
 * direction to - from, with no falloff.
 * Written from RISpec 3.2 Appendix A (A.3, "Distant light source"), with the
 * common shadowname parameter: a shadow map, or "raytrace" for shadow rays.
 */

light
distantlight(
    float intensity = 1;
    color lightcolor = 1;
    point from = point "shader" (0, 0, 0);
    point to = point "shader" (0, 0, 1);
    string shadowname = "")
{
    solar(to - from, 0.0) {
        Cl = intensity * lightcolor;
        if (shadowname != "")
            Cl *= 1 - shadow(shadowname, Ps);
    }
}
