/* spotlight.sl - point light restricted to a cone around from -> to: the
 * beam falls off as cos(angle)^beamdistribution and 1/distance^2, and its
 * edge is blended over conedeltaangle with smoothstep.
 * Written from RISpec 3.2 Appendix A (A.3, "Spotlight source"), with the
 * common shadowname parameter: a shadow map, or "raytrace" for shadow rays.
 */

light
spotlight(
    float intensity = 1;
    color lightcolor = 1;
    point from = point "shader" (0, 0, 0);
    point to = point "shader" (0, 0, 1);
    float coneangle = radians(30);
    float conedeltaangle = radians(5);
    float beamdistribution = 2;
    string shadowname = "")
{
    float atten, cosangle;
    uniform vector A = (to - from) / length(to - from);

    illuminate(from, A, coneangle) {
        cosangle = (L . A) / length(L);
        atten = pow(cosangle, beamdistribution) / (L . L);
        atten *= smoothstep(cos(coneangle), cos(coneangle - conedeltaangle),
                            cosangle);
        Cl = atten * intensity * lightcolor;
        if (shadowname != "")
            Cl *= 1 - shadow(shadowname, Ps);
    }
}
