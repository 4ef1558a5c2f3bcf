/* pointlight.sl - light cast in all directions from the point "from",
 * falling off with the square of the distance.
 * Written from RISpec 3.2 Appendix A (A.3, "Point light source"), with the
 * common shadowname parameter: a shadow map, or "raytrace" for shadow rays.
 */

light
pointlight(
    float intensity = 1;
    color lightcolor = 1;
    point from = point "shader" (0, 0, 0);
    string shadowname = "")
{
    illuminate(from) {
        Cl = intensity * lightcolor / (L . L);
        if (shadowname != "")
            Cl *= 1 - shadow(shadowname, Ps);
    }
}
