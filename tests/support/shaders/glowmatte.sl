/* glowmatte.sl - a matte surface that glows: Ke (match it with Attribute "irradiance" "color
 * emission", which is how ray hits see the glow) plus Cs x its indirect light, "bounces" deep,
 * the bounces below the first by paths ("pathtrace" 1) or by caches (0). "maxerror" 0: every
 * point samples its own hemisphere. The global-illumination tests' furnace.
 */

surface
glowmatte(
    color Ke = 0;
    float samples = 64;
    float maxerror = 0;
    float bounces = 1;
    float pathtrace = 1)
{
    normal Nf = faceforward(normalize(N), I);
    Oi = 1;
    Ci = Ke + Cs * indirectdiffuse(P, Nf, samples, "maxerror", maxerror, "bounces", bounces,
                                   "pathtrace", pathtrace);
}
