/* indirectmatte.sl - a matte surface lit by its lights and by one bounce of
 * diffuse light from the scene (indirectdiffuse(): the irradiance cache, or
 * brute force when "maxerror" is 0).
 */

surface
indirectmatte(
    float Ka = 1;
    float Kd = 1;
    float samples = 256;
    float maxerror = -1)
{
    normal Nf = faceforward(normalize(N), I);

    Oi = Os;
    Ci = Os * Cs * (Ka * ambient() + Kd * (diffuse(Nf) +
                    indirectdiffuse(P, Nf, samples, "maxerror", maxerror)));
}
